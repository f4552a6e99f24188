"""Multiple shooting: the periodic-orbit residual over m segments, its Jacobian, the monodromy.

For Z = (x_0, ..., x_{m-1}, T, lam) (m d + 2 unknowns) and segments of equal duration T / m,

    r_k = phi(T/m; x_k, lam) - x_{k+1}      k = 0 .. m-1,  x_m = x_0
    r_m = x_0[p]                            the phase condition of single shooting

(m d + 1 equations). The Jacobian is block-cyclic bidiagonal, from the variational equations of
each segment (Phi_k = dphi/dx_k, s_k = dphi/dlam):

    dr_k/dx_k = Phi_k,  dr_k/dx_{k+1} = -I,  dr_k/dT = f(phi_k) / m,  dr_k/dlam = s_k

and the monodromy matrix is the product Phi_{m-1} ... Phi_0. With m = 1 this is single
shooting (shooting.py). Multiple shooting is for cycles whose monodromy is badly conditioned
(strongly unstable cycles: a single flow over the whole period amplifies the integration error
and the Newton error by the largest multiplier; over a segment only by its m-th root).

``po.multiple.MultipleShooting`` is their discretisation (``ContinuationOptions.shooting='auto'``
hands the steps from strongly unstable cycles to it). Limitation: a parameter other than the
speed is not supported here (dphi/dlam is the speed's variational equation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .shooting import IntegratorSettings, ShootingEval, _flow


@dataclass
class MultiEval:
    """One evaluation of the multiple-shooting residual."""

    ok: bool
    residual: np.ndarray   # (m d + 1,)
    jacobian: np.ndarray   # (m d + 1, m d + 2)
    monodromy: np.ndarray  # (d, d): Phi_{m-1} ... Phi_0
    segment_ends: np.ndarray  # (m, d): phi(T/m; x_k)
    phis: list = None         # the segments' Phi_k
    svecs: list = None        # the segments' dphi/dlam
    tail: np.ndarray = None   # (n_tracked, 2): max and min of each tracked component over the orbit
    n_rhs: int = 0
    n_steps: int = 0
    n_switch: int = 0
    status_code: int = 0      # of the flow that failed (-1: invalid unknowns), as ShootingEval's


def split(problem, z, m: int, settings: IntegratorSettings = IntegratorSettings()) -> np.ndarray:
    """The multiple-shooting unknowns Z of the single-shooting point z = (x0, T, lam): the states
    at t = k T / m along the orbit from x0 (plain flows)."""
    d = problem.dim
    T, lam = float(z[d]), float(z[d + 1])
    xs = [np.asarray(z[:d], float)]
    for _ in range(m - 1):
        res = _flow(problem, xs[-1], T / m, lam, settings, False)
        xs.append(np.asarray(res[1], float))
    return np.concatenate(xs + [[T, lam]])


def evaluate_multi(problem, Z, m: int, settings: IntegratorSettings = IntegratorSettings(),
                   jacobian: bool = True) -> MultiEval:
    """Residual (and Jacobian, monodromy) of the multiple-shooting problem at Z (speed only)."""
    if not problem.is_speed:
        raise NotImplementedError("multiple shooting supports the speed as continuation parameter only")
    d = problem.dim
    Z = np.asarray(Z, float)
    T, lam = float(Z[m * d]), float(Z[m * d + 1])
    X = Z[:m * d].reshape(m, d)
    n = m * d
    r = np.empty(n + 1)
    J = np.zeros((n + 1, n + 2))
    M = np.eye(d)
    ends = np.full((m, d), np.nan)
    phis, svecs = [], []
    tail = None
    n_rhs = n_steps = n_sw = 0
    ok = T > 0 and bool(np.isfinite(Z).all())
    code = 0 if ok else -1
    for k in range(m):
        if not ok:
            break
        res = _flow(problem, X[k], T / m, lam, settings, jacobian)
        ok = int(res[0]) == 0
        code = int(res[0])
        xe = np.asarray(res[1], float)
        ends[k] = xe
        tk = np.asarray(res[10], float)
        tail = tk.copy() if tail is None else np.column_stack([np.maximum(tail[:, 0], tk[:, 0]),
                                                               np.minimum(tail[:, 1], tk[:, 1])])
        n_rhs += int(res[8])
        n_steps += int(res[6]) + int(res[7])
        n_sw += int(res[9])
        k1 = (k + 1) % m
        r[k * d:(k + 1) * d] = xe - X[k1]
        if jacobian and ok:
            Phi = np.asarray(res[2], float)
            J[k * d:(k + 1) * d, k * d:(k + 1) * d] += Phi
            J[k * d:(k + 1) * d, k1 * d:(k1 + 1) * d] -= np.eye(d)
            J[k * d:(k + 1) * d, n] = problem.vector_field(xe, lam) / m
            J[k * d:(k + 1) * d, n + 1] = np.asarray(res[3], float)
            M = Phi @ M
            phis.append(Phi)
            svecs.append(np.asarray(res[3], float))
    r[n] = X[0, problem.phase_index]
    J[n, problem.phase_index] = 1.0
    ok = ok and bool(np.isfinite(r).all()) and (not jacobian or bool(np.isfinite(J).all()))
    if not ok and code == 0:
        code = -1  # non-finite residual or Jacobian
    return MultiEval(ok, r, J, M, ends, phis, svecs, tail, n_rhs, n_steps, n_sw, code)


def as_single(problem, Z, m: int, mev: MultiEval):
    """The single-shooting evaluation (shooting.ShootingEval) of the cycle x0 = Z[:d] assembled
    from the segments: monodromy = product of the segments', dphi/dlam chained through them,
    f at the end of the last segment; residual = the last segment's mismatch."""
    d = problem.dim
    n = m * d
    lam = float(Z[n + 1])
    x0 = np.asarray(Z[:d], float)
    xT = mev.segment_ends[-1]
    r = np.empty(d + 1)
    r[:d] = xT - x0
    r[d] = x0[problem.phase_index]
    J = np.zeros((d + 1, d + 2))
    if mev.ok and mev.phis:
        s = np.zeros(d)
        for Phi, sk in zip(mev.phis, mev.svecs):
            s = Phi @ s + sk
        J[:d, :d] = mev.monodromy - np.eye(d)
        J[:d, d] = problem.vector_field(xT, lam)
        J[:d, d + 1] = s
        J[d, problem.phase_index] = 1.0
    i = 0  # the lateral channel is the first tracked component
    return ShootingEval(bool(mev.ok), 0 if mev.ok else 1, r, J, mev.monodromy, xT, float(mev.tail[i, 0]),
                        float(mev.tail[i, 1]), mev.n_rhs, mev.n_steps, mev.n_switch, mev.tail)


__all__ = ["MultiEval", "split", "evaluate_multi", "as_single"]
