"""A model's hand-written derivatives against its right-hand side: the Jacobian df/dx and df/dV
compared with central differences of f at test states away from the switching surfaces.

Every engine trusts ``jac`` and ``dfdV``: a wrong entry does not fail, it moves the eigenvalues
(one flipped sign reads as 'unstable over the whole range') or slows Newton. The check is what a
model author runs once after writing the kernels (``railhopf models NAME --check``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..results import Status, to_jsonable
from .owner import model_of

#: relative central-difference step, in units of each state's scale (and of the speed)
STEP = 1e-6
#: largest accepted error of an entry, relative to the largest entry of its row in scaled units.
#: Central differences at STEP leave ~1e-10 (truncation ~STEP^2, rounding ~1e-16 / STEP); a
#: spline-tabulated contact adds kinks of that order; a wrong term is of the order of its row.
TOLERANCE = 1e-5
#: test states drawn (seeded) within this many state scales of the equilibrium
SPREAD = 0.3


@dataclass(frozen=True)
class DerivativeCheck:
    """Result of :func:`check_derivatives`.

    ``jacobian_error`` / ``dfdV_error``: the largest error of an entry over the test states,
    relative to the largest entry of its row in scaled units (|J_ij - D_ij| s_j / max_k |J_ik| s_k,
    s the state scales; for df/dV the row scale is the same). ``worst_jacobian``: (row state,
    column state, analytic, central difference) at the worst entry; ``worst_dfdV``: (state,
    analytic, central difference). ``status`` SUCCESS when both errors are within ``tolerance``,
    else CHECK_FAILED with the entries named in ``message``."""

    model: str
    speed: float
    n_states: int
    jacobian_error: float
    worst_jacobian: tuple
    dfdV_error: float
    worst_dfdV: tuple
    tolerance: float
    status: Status
    message: str

    @property
    def ok(self) -> bool:
        return self.status.ok

    def to_dict(self) -> dict:
        return to_jsonable({
            "model": self.model, "speed": self.speed, "n_test_states": self.n_states, "status": self.status.code,
            "message": self.message, "tolerance": self.tolerance,
            "jacobian_error": self.jacobian_error,
            "worst_jacobian": dict(zip(("row", "column", "analytic", "central_difference"), self.worst_jacobian)),
            "dfdV_error": self.dfdV_error,
            "worst_dfdV": dict(zip(("state", "analytic", "central_difference"), self.worst_dfdV)),
        })


def _test_states(model, params, V, x, n, seed):
    """x itself, or n states near the equilibrium, each at least 1e-3 scales from every surface
    (the kernels are only piecewise smooth)."""
    scale = np.abs(model.x_scale(params)[0])
    scale = np.where(np.isfinite(scale) & (scale > 0), scale, 1.0)
    if x is not None:
        return [model.check_state(x, "x")], scale
    try:
        xe = model.equilibrium_state(params, V)
    except (ParameterError, np.linalg.LinAlgError):
        xe = np.zeros(model.dim)
    rng = np.random.default_rng(seed)
    lim = model.limits()
    comp = [s.component for s in model.surfaces]
    states, tries = [], 0
    while len(states) < n and tries < 50 * n:
        tries += 1
        xs = xe + SPREAD * scale * rng.uniform(-1.0, 1.0, model.dim)
        if np.any(np.abs(xs) >= 0.5 * lim):
            continue
        g = model.switch_values(params, xs)
        if g.size and np.any(np.abs(g) < 1e-3 * scale[comp]):
            continue
        states.append(xs)
    if not states:
        raise ParameterError(f"model {model.name!r}: no test state away from its switching surfaces near the "
                             "equilibrium; give x")
    return states, scale


def check_derivatives(params, speed: float, x=None, *, n_states: int = 3, seed: int = 0,
                      tolerance: float = TOLERANCE) -> DerivativeCheck:
    """Compare the model's ``jac`` and ``dfdV`` with central differences of its ``rhs``.

    Parameters
    ----------
    params : the model's parameter set (``load_preset(model=...)``)
    speed : float
        The speed (or the model's V) [m/s] at which to check.
    x : array, optional
        One state to check at; default ``n_states`` seeded states within 0.3 scales of the
        equilibrium and at least 1e-3 scales away from every switching surface.
    tolerance : float
        Largest accepted entry error relative to its row (default 1e-5; see ``TOLERANCE``).

    Returns
    -------
    DerivativeCheck; a wrong derivative is a status (CHECK_FAILED) naming the entry, not an
    exception.
    """
    model = model_of(params)
    V = model.check_speed(speed)
    if not (isinstance(n_states, int) and n_states >= 1):
        raise ParameterError(f"n_states={n_states!r} must be an integer >= 1")
    states, scale = _test_states(model, params, V, x, n_states, seed)
    names = model.state_names
    d = model.dim
    worst_j, err_j = (names[0], names[0], 0.0, 0.0), 0.0
    worst_v, err_v = (names[0], 0.0, 0.0), 0.0
    for xs in states:
        J = model.jacobian(params, V, xs)
        D = np.empty((d, d))
        for j in range(d):
            h = STEP * max(scale[j], abs(xs[j]))
            xp, xm = xs.copy(), xs.copy()
            xp[j] += h
            xm[j] -= h
            D[:, j] = (model.rhs(params, V, xp) - model.rhs(params, V, xm)) / (2 * h)
        row = np.maximum(np.max(np.abs(J) * scale, axis=1), np.max(np.abs(D) * scale, axis=1))
        row = np.where(row > 0, row, 1.0)
        E = np.abs(J - D) * scale / row[:, None]
        i, j = np.unravel_index(int(np.argmax(E)), E.shape)
        if E[i, j] > err_j or not math.isfinite(E[i, j]):
            err_j, worst_j = float(E[i, j]), (names[i], names[j], float(J[i, j]), float(D[i, j]))
        hv = STEP * max(abs(V), 1.0)
        dv = model.dfdV(params, V, xs)
        Dv = (model.rhs(params, V + hv, xs) - model.rhs(params, V - hv, xs)) / (2 * hv)
        # a speed step of 1 m/s (or |V|) against the same row scale
        ev = np.abs(dv - Dv) * max(abs(V), 1.0) / np.maximum(row, np.abs(Dv) * max(abs(V), 1.0))
        k = int(np.argmax(ev))
        if ev[k] > err_v or not math.isfinite(ev[k]):
            err_v, worst_v = float(ev[k]), (names[k], float(dv[k]), float(Dv[k]))
    bad = []
    if not err_j <= tolerance:
        r, c, a, n = worst_j
        bad.append(f"jac[{r}, {c}] = {a:.6g} but central differences of rhs give {n:.6g} "
                   f"(error {err_j:.2g} of the row, tolerance {tolerance:g})")
    if not err_v <= tolerance:
        s, a, n = worst_v
        bad.append(f"dfdV[{s}] = {a:.6g} but central differences of rhs give {n:.6g} "
                   f"(error {err_v:.2g} of the row, tolerance {tolerance:g})")
    status = Status.SUCCESS if not bad else Status.CHECK_FAILED
    msg = (f"jac and dfdV agree with central differences of rhs at {len(states)} test state(s) "
           f"(errors {err_j:.1e} and {err_v:.1e} of the row)") if not bad else "; ".join(bad)
    return DerivativeCheck(model.name, V, len(states), err_j, worst_j, err_v, worst_v, float(tolerance), status, msg)


__all__ = ["DerivativeCheck", "check_derivatives", "TOLERANCE", "STEP"]
