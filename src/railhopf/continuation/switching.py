"""Branch switching at a branch point (symmetry-breaking pitchfork) or a period doubling of cycles.

Symmetry. A model may declare a reflection S (diagonal, S^2 = I) with f(S x) = S f(x). A cycle x(t)
of period T is then symmetric in one of two ways (Kuznetsov 2004, Sect. 7.4; Swift & Wiesenfeld
1984):

* spatio-temporal, x(t + T/2) = S x(t) (the hunting cycle of a vehicle on straight track, S = -I:
  it swings as far left as right). The monodromy is the square of the half-period map
  H = S Phi(T/2); a multiplier nu = -1 of H is a multiplier +1 of Phi = H^2 that does not come from
  the phase direction: the symmetric cycle loses its symmetry in a pitchfork, and the
  asymmetric cycles branch off along the eigenvector of H for -1.
* pointwise, S x(t) = x(t) (the cycle lies in the fixed space of S). Phi commutes with S; a
  multiplier +1 with an eigenvector in the antisymmetric subspace S v = -v is the pitchfork,
  and that eigenvector is the direction of the new branch.

Either way the direction is the null vector of (H + I) (up to the phase direction f(x0), which H
leaves fixed) or of (Phi - I) restricted to the antisymmetric subspace, with the phase condition
v[k] = 0 (k = ``problem.phase_index``); the
symmetric branch's own direction (the tangent) is not in that null space, so no bifurcation
equation has to be solved. A cycle of neither kind falls back to the second null vector of the
shooting Jacobian orthogonal to the branch tangent (scaled norm).

Period doubling. At a multiplier -1 with eigenvector v, the doubled cycle branches off the cycle
counted twice: its first guess is (x0 + eps v, 2T, lam), v made to satisfy the phase condition by
adding a multiple of f(x0) (which only shifts the phase of the base cycle).

Both switches take the first cycle of the new branch by a corrector on the plane
d . (w - w_bp) = ds (d the scaled direction), which excludes the old branch near the point,
and then follow it with the pseudo-arclength continuation of ``palc.run``.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..errors import ParameterError
from ..results import Provenance, Status
from .assemble import Checkpoints, assemble_branch, empty_branch
from .halfperiod import cycle_symmetry
from .newton import newton, tangent
from .palc import make_point, run
from .po import SingleShooting, discretisation
from .reasons import DROPPED, StopReason
from .shooting import _flow, evaluate, flow_counts, settings_of
from .stops import bounds_stop, trim


def asymmetry(problem, z, kind: str, settings) -> np.ndarray:
    """How far the cycle z is from the symmetry ``kind`` (scaled): phi(T/2) - S x0 for
    'spatio-temporal', S x0 - x0 for 'pointwise'; it changes sign on a branch through a symmetric
    cycle."""
    S = np.asarray(problem.symmetry, float)
    d = problem.dim
    x0 = np.asarray(z[:d], float)
    if kind == "pointwise":
        return (S * x0 - x0) / problem.x_scale
    out = _flow(problem, x0, 0.5 * float(z[d]), float(z[d + 1]), settings, False)
    return (np.asarray(out[1]) - S * x0) / problem.x_scale


def _null_vector(A: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit null vector of A (smallest right singular vector) and its relative singular value."""
    _, sv, vt = np.linalg.svd(A)
    return vt[-1], float(sv[-1] / max(sv[0], 1e-300))


def pitchfork_direction(problem, z, settings, branch_tangent=None):
    """Direction (in z = (x0, T, lam), unscaled) of the asymmetric branch at the branch point z,
    the symmetry found, and the relative smallest singular value of the restricted system (~0 at
    a branch point). See the module docstring."""
    d, k = problem.dim, problem.phase_index
    kind, H = cycle_symmetry(problem, z, settings, variational=True)
    ek = np.zeros(d)
    ek[k] = 1.0
    v = np.zeros(d + 2)
    if kind == "spatio-temporal":
        # (H + I) v = 0 up to the phase direction f (H f = f): the null vector of
        # [[H + I, -f], [e_k, 0]] is (v + alpha f, 2 alpha) with the phase condition met
        f = problem.vector_field(z[:d], float(z[d + 1]))
        f = f / np.linalg.norm(f / problem.x_scale)
        A = np.zeros((d + 1, d + 1))
        A[:d, :d] = H + np.eye(d)
        A[:d, d] = -f
        A[d, :d] = ek
        x, sigma = _null_vector(A)
        v[:d] = x[:d]
        return v, kind, sigma
    ev = evaluate(problem, z, settings, jacobian=True)
    if kind == "pointwise":
        S = np.asarray(problem.symmetry, float)
        Q = np.eye(d)[:, S < 0]
        a, sigma = _null_vector(np.vstack([(ev.monodromy - np.eye(d)) @ Q, ek @ Q]))
        v[:d] = Q @ a
        return v, kind, sigma
    # no symmetry recognised: the null vector of the scaled shooting Jacobian orthogonal to the
    # branch tangent
    Sz = problem.z_scale
    Jw = ev.jacobian * Sz[None, :]
    _, sv, vt = np.linalg.svd(Jw)
    N = vt[-2:].T  # the two smallest: a 2-D null space at a branch point
    if branch_tangent is not None:
        t = np.asarray(branch_tangent, float)
        t = t / np.linalg.norm(t)
        c = N.T @ t
        w = N @ np.array([-c[1], c[0]])
    else:
        w = N[:, 0]
    sigma = float(sv[-2] / sv[0])
    return w * Sz, kind, sigma


def doubling_direction(problem, z, settings):
    """Direction of the doubled branch at a period-doubling point z: the eigenvector v of the
    monodromy for the multiplier nearest -1, made to satisfy the phase condition with f(x0);
    returns (direction in z of the doubled problem, unscaled; the multiplier)."""
    d, k = problem.dim, problem.phase_index
    ev = evaluate(problem, z, settings, jacobian=True)
    mu, vecs = np.linalg.eig(ev.monodromy)
    j = int(np.argmin(np.abs(mu + 1.0)))
    v = vecs[:, j].real.copy()
    f = problem.vector_field(z[:d], float(z[d + 1]))
    if abs(f[k]) > 1e-12 * max(np.linalg.norm(f), 1e-300):
        v = v - (v[k] / f[k]) * f
    else:
        v[k] = 0.0
    out = np.zeros(d + 2)
    out[:d] = v
    return out, complex(mu[j])


def switch_branch(branch, point, *, vmin: float | None = None, vmax: float | None = None, ds: float | None = None,
                  options=None, checkpoint=None):
    """Follow the branch that bifurcates at ``point`` of ``branch``.

    Parameters
    ----------
    branch : CycleBranch   from ``continue_cycles`` / ``continue_hunting``
    point : SpecialPoint   a located (status SUCCESS) 'branch_point' or 'period_doubling' of it
    vmin, vmax : float     parameter range of the new branch (default: the branch's)
    ds : float             the first step from the point (scaled arclength; default 0.1 options.ds;
                           retried 4 and 16 times shorter if the corrector fails)
    options : ContinuationOptions (default: the branch's)
    checkpoint : callable or None  ``checkpoint(branch)`` with the new branch so far (as
                           :func:`continue_cycles`)

    Returns
    -------
    CycleBranch of the new cycles (``start`` = 'branch_point' or 'period_doubling'), their
    multipliers and special points: for a branch point the asymmetric cycles (one of the two
    mirror-image halves, the other is its image under S), for a period doubling the cycles of
    period about 2T. ``stats`` has 'symmetry' (branch point) or 'multiplier' (period doubling)
    and 'direction_sigma'. A corrector that does not converge from the point is a status
    (NEWTON_FAILED) with the reason.

    Raises
    ------
    ParameterError when ``point`` is not a located branch point or period doubling, or the
    branch does not carry its problem.

    References: Kuznetsov (2004), Sect. 7.4 and 10.3; Seydel (2010), Ch. 5 and 7; Doedel et al.,
    AUTO-07p manual (branch switching at BP and PD of periodic orbits).
    """
    if branch.context is None:
        raise ParameterError("switch_branch needs a branch computed by continue_cycles/continue_hunting")
    if point.kind not in ("branch_point", "period_doubling"):
        raise ParameterError(f"point.kind={point.kind!r}: switch_branch needs a 'branch_point' or a "
                             "'period_doubling' point")
    if not point.status.ok:
        raise ParameterError(f"the {point.kind} point at {point.value:.9g} is only {point.status.code}, not located: "
                             "tighten locate_tol or locate_max_iter and continue again")
    problem, opts = branch.context
    options = options or opts
    lo, hi = branch.value_range
    vmin = lo if vmin is None else float(vmin)
    vmax = hi if vmax is None else float(vmax)
    if not (np.isfinite(vmin) and np.isfinite(vmax) and vmin < point.value < vmax):
        raise ParameterError(f"need vmin < point.value = {point.value:.9g} < vmax; got vmin={vmin!r}, vmax={vmax!r}")
    ds = float(0.1 * options.ds if ds is None else ds)
    if not (math.isfinite(ds) and ds > 0):
        raise ParameterError(f"ds={ds!r} must be a number > 0 (scaled arclength)")
    t_start = time.perf_counter()
    counts0 = flow_counts()
    settings = settings_of(options)
    z = point.z()
    start = point.kind
    prov = Provenance.of(problem.params, options, param=problem.param, vmin=vmin, vmax=vmax, start=start,
                         start_value=point.value)
    stats = {}
    if point.kind == "branch_point":
        k = point.index
        t_branch = (branch.x0[k + 1] - branch.x0[k]) if branch.values.size > k + 1 else None
        if t_branch is not None:
            t_branch = np.concatenate([t_branch, [branch.period_s[k + 1] - branch.period_s[k],
                                                  branch.values[k + 1] - branch.values[k]]]) / problem.z_scale
        direction, sym, sigma = pitchfork_direction(problem, z, settings, t_branch)
        stats["symmetry"] = sym
    else:
        direction, mu = doubling_direction(problem, z, settings)
        z = z.copy()
        z[problem.dim] *= 2.0  # the doubled period
        sigma = abs(mu + 1.0)
        stats["multiplier"] = [mu.real, mu.imag]
    stats["direction_sigma"] = sigma
    S = problem.z_scale
    dw = direction / S
    dw = dw / np.linalg.norm(dw)
    c = dw / S
    # the first cycle; a failed corrector (the new branch bends sharply, e.g. at a flange) is
    # retried with a step 4 and 16 times shorter
    for ds_try in (ds, ds / 4, ds / 16):
        res = newton(SingleShooting(problem, settings), z + ds_try * dw * S, c, float(c @ z + ds_try),
                     tol=options.newton_tol,
                     max_iter=max(options.newton_max_iter, 12), max_update=50.0)
        if res.converged:
            break

    def failed(msg):
        out = empty_branch(problem, options, None, start, Status.NEWTON_FAILED, msg, prov, t_start, (vmin, vmax))
        out.stats.update(stats)
        return out

    if not res.converged:
        return failed(f"no cycle of the new branch at ds={ds:g}, {ds / 4:g} or {ds / 16:g} from the "
                      f"{point.kind.replace('_', ' ')} at {point.value:.9g}: {res.reason}; not tried: a still "
                      "smaller ds, tighter integrator tolerances, or the branch point at the other end of the new "
                      "branch if there is one")
    try:
        t = tangent(problem, res.ev.jacobian, dw)
    except np.linalg.LinAlgError:
        return failed("the tangent at the first cycle of the new branch is singular; not tried: another ds")
    first = make_point(problem, res, dw, t)
    saved = Checkpoints(checkpoint, problem, options, None, start, prov, t_start, counts0, (vmin, vmax))
    saved.begin((), first)
    bounds = bounds_stop(problem, options, vmin, vmax, first)
    sym = stats.get("symmetry") if point.kind == "branch_point" else None
    m_first = asymmetry(problem, first.z, sym, settings) if sym in ("spatio-temporal", "pointwise") else None

    def stop(pt):
        why = bounds(pt)
        if why is None and m_first is not None:
            # the asymmetric cycles end where they rejoin the symmetric branch: the asymmetry
            # vector vanishes there, and beyond it the continuation would go on along the mirror
            # image (the branches cross at a branch point)
            m = asymmetry(problem, pt.z, sym, settings)
            why = StopReason.SYMMETRIC if not float(m @ m_first) > 0 else None
        if why not in DROPPED:
            saved.kept(pt)
        return why

    r = trim(run(discretisation(problem, options, first), first, options, stop))
    if r.stop is StopReason.SYMMETRIC and len(r.points) > 1:
        r = dataclasses.replace(r, points=r.points[:-1])  # past the symmetric cycle, on the mirror image
    out = assemble_branch(problem, options, r.points, [r], None, start, prov, t_start, counts0, (vmin, vmax), r.reason,
                          f"switched at the {point.kind.replace('_', ' ')} at {point.value:.9g}; ")
    out.stats.update(stats)
    return out


__all__ = ["asymmetry", "pitchfork_direction", "doubling_direction", "switch_branch"]
