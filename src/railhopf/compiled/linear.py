"""Compiled linear-stability kernels of any model (also a template: see railhopf.compiled.engines): the Jacobian at the equilibrium, its spectral
abscissa, the critical-speed search and its parallel batch over parameter sets.

``kf`` = (rhs, jac, zero_eq, lim): the model's kernels as first-class function values
(``railhopf.models.kernels``), whether x = 0 is its equilibrium, and the limits of its domain
per state (``Model.domain_limits``: a root beyond them is not an equilibrium).
The equilibrium at speed V is found by Newton's method from x = 0 (for a model with f(0) = 0,
such as a vehicle on straight track, that is one right-hand-side evaluation and x = 0 exactly).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


# BEGIN KERNEL BINDING (see compiled/integrator.py: helpers reach the kernels only through these)
@njit(cache=True, inline="always")
def _bind(rhs, jac, zero_eq, lim):
    return (rhs, jac, zero_eq, lim)


@njit(cache=True, inline="always")
def _rhs(kf):
    return kf[0]


@njit(cache=True, inline="always")
def _jac(kf):
    return kf[1]
# END KERNEL BINDING

# outcome codes of critical_speed_search (read by railhopf.linear, mapped to Status there)
CS_FOUND = 0            # a loss of stability in the range
CS_STABLE = 1           # stable over the whole range
CS_UNSTABLE = 2         # unstable over the whole range
CS_RESTABILISES = 3     # unstable at vmin, stable again later, no loss of stability after that

#: an undamped oscillation's real part is the eigensolver's rounding (~1e-16 |lambda|, of either
#: sign from speed to speed: a car's frame pitch on rigid wheelsets has no damping at all), so the
#: stability test is Re(lambda) < NEUTRAL_ZETA |lambda|, a damping ratio above -1e-11: the
#: abscissa is taken of Re - NEUTRAL_ZETA |lambda|, which keeps it continuous in the speed (a
#: simple root for Brent). The hunting mode (~30 rad/s, dRe/dV ~ 0.1 1/s per m/s) crosses it
#: 3e-9 m/s after Re = 0, within the search's xtol
NEUTRAL_ZETA = 1e-11
NEWTON_TOL = 1e-12   # |f| relative to 1 + |x| at which the equilibrium is accepted
NEWTON_MAXIT = 50
NEWTON_STEP_TOL = 1e-12  # a Newton step this small relative to 1 + |x| ends the iteration
NEWTON_HALVINGS = 30     # step halvings before Newton gives up
HOMOTOPY_STEPS = 8       # speed steps of the fallback from V / 8 to V


@njit(cache=True)
def _norm(f, d):
    s = 0.0
    for i in range(d):
        s += f[i] * f[i]
    return np.sqrt(s)


@njit(cache=True)
def _newton(kf, d, V, p, x):
    """Damped Newton's method on f(x; V) = 0 from x (updated in place); True when converged.

    A full step is taken whenever it reduces |f|; otherwise it is halved until it does (a
    vehicle in a curve: from x = 0 the saturating creep forces make the full step overshoot by
    centimetres).
    """
    f = np.empty(d)
    fn = np.empty(d)
    xn = np.empty(d)
    J = np.empty((d, d))
    _rhs(kf)(x, V, p, f)
    nf = _norm(f, d)
    for _ in range(NEWTON_MAXIT):
        fmax = 0.0
        xmax = 0.0
        for i in range(d):
            fmax = max(fmax, abs(f[i]))
            xmax = max(xmax, abs(x[i]))
        if fmax <= NEWTON_TOL * (1.0 + xmax):
            return True
        if not np.isfinite(fmax):
            return False
        _jac(kf)(x, V, p, J)
        if not _finite(J):
            return False
        try:
            dx = np.linalg.solve(J, f)
        except Exception:  # singular Jacobian: no Newton step
            return False
        lam = 1.0
        accepted = False
        for _h in range(NEWTON_HALVINGS):
            for i in range(d):
                xn[i] = x[i] - lam * dx[i]
            # a step out of the model's domain is shortened like one that does not reduce |f|:
            # beyond a vehicle's contact table the kernels extrapolate the end cell, and a
            # residual that falls there leads Newton away (the car on the constrained contact in
            # the 1600 m curve at 8.98 m/s: a 2 cm first step, a singular Jacobian three later)
            if not _inside(kf, xn, d):
                lam *= 0.5
                continue
            _rhs(kf)(xn, V, p, fn)
            nfn = _norm(fn, d)
            if np.isfinite(nfn) and nfn < (1.0 - 1e-4 * lam) * nf:
                accepted = True
                break
            lam *= 0.5
        dmax = 0.0
        for i in range(d):
            dmax = max(dmax, abs(lam * dx[i]))
        # a stiff model's residual floors at the rounding of its large cancelling forces (a
        # vehicle's contact forces: |f| ~ 1e-11 at the root); a Newton step at the rounding of
        # x is convergence as well
        if dmax <= NEWTON_STEP_TOL * (1.0 + xmax):
            if accepted:
                for i in range(d):
                    x[i] = xn[i]
            return True
        if not accepted:
            return False
        for i in range(d):
            x[i] = xn[i]
            f[i] = fn[i]
        nf = nfn
    return False


@njit(cache=True)
def equilibrium(kf, d, V, p):
    """(ok, x): the equilibrium f(x; V) = 0 by damped Newton from x = 0 (x = 0 itself, without
    evaluating f, for a model that declares it the equilibrium at every speed: kf[2]).

    When Newton fails from x = 0 the speed is raised to V in HOMOTOPY_STEPS steps from V /
    HOMOTOPY_STEPS, each solve starting from the previous equilibrium (quasi-static curving at
    high cant deficiency starts far from x = 0).
    """
    x = np.zeros(d)
    if kf[2]:
        return True, x
    # a root beyond the model's domain is not an equilibrium of the model: measured,
    # the car in the 1600 m curve at 17.8195 m/s, where Newton from x = 0 converged to a
    # wheelset at y = 17.76 mm, beyond the contact table's 17 mm (the kernels extrapolate the
    # end cell there, the simulation ends at that surface as derailment)
    if _newton(kf, d, V, p, x) and _inside(kf, x, d):
        return True, x
    x[:] = 0.0
    ok = True
    for k in range(1, HOMOTOPY_STEPS + 1):
        if not _newton(kf, d, V * k / HOMOTOPY_STEPS, p, x):
            ok = False
            break
    if ok and _inside(kf, x, d):
        return True, x
    # Newton from x = 0 fails at isolated speeds (measured: the car in the 1600 m curve at
    # 26.25 m/s, converging at 26.0 and 26.5): start from the equilibrium of a speed 1 % off
    for s in (0.99, 1.01, 0.97, 1.03):
        x[:] = 0.0
        if _newton(kf, d, V * s, p, x) and _newton(kf, d, V, p, x) and _inside(kf, x, d):
            return True, x
    return False, x


@njit(cache=True)
def _inside(kf, x, d):
    """True when every |x_i| is within the model's domain (``Model.domain_limits``)."""
    lim = kf[3]
    for i in range(d):
        if not abs(x[i]) <= lim[i]:
            return False
    return True


@njit(cache=True)
def _finite(A):
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            if not np.isfinite(A[i, j]):
                return False
    return True


@njit(cache=True)
def linear_matrix(kf, d, V, p):
    """A(V) = df/dx at the equilibrium (NaN where no equilibrium was found)."""
    A = np.empty((d, d))
    ok, x = equilibrium(kf, d, V, p)
    if not ok:
        A[:, :] = np.nan
        return A
    _jac(kf)(x, V, p, A)
    return A


@njit(cache=True)
def spectral_abscissa(kf, d, V, p):
    """Largest Re(lambda) - NEUTRAL_ZETA |lambda| of the eigenvalues of A(V) [1/s] (NaN without an
    equilibrium): negative when every mode is damped or undamped, positive when one grows."""
    A = linear_matrix(kf, d, V, p)
    if not _finite(A):
        return np.nan
    ev = np.linalg.eigvals(A.astype(np.complex128))
    m = -np.inf
    for k in range(ev.shape[0]):
        g = ev[k].real - NEUTRAL_ZETA * abs(ev[k])
        if g > m:
            m = g
    return m


@njit(cache=True)
def char_poly(A):
    """Coefficients (a1, a2, a3, a4) of det(sI - A) = s^4 + a1 s^3 + a2 s^2 + a3 s + a4 of a 4 x 4
    matrix (Faddeev-LeVerrier)."""
    n = A.shape[0]
    M = np.eye(n)
    c = np.zeros(n + 1)
    c[0] = 1.0
    AM = np.empty((n, n))
    for k in range(1, n + 1):
        # AM = A @ M
        for i in range(n):
            for j in range(n):
                s = 0.0
                for q in range(n):
                    s += A[i, q] * M[q, j]
                AM[i, j] = s
        tr = 0.0
        for i in range(n):
            tr += AM[i, i]
        c[k] = -tr / k
        for i in range(n):
            for j in range(n):
                M[i, j] = AM[i, j]
            M[i, i] += c[k]
    return c[1], c[2], c[3], c[4]


@njit(cache=True)
def hurwitz_unstable(kf, d, V, p):
    """True when A(V) has an eigenvalue with Re >= 0.

    For 4 states, Routh-Hurwitz on the quartic: all roots of a real quartic with positive
    coefficients lie in Re < 0 exactly when D3 = a1 a2 a3 - a1^2 a4 - a3^2 > 0. That costs ~100
    flops against a LAPACK call, so the scan uses it and only the refinement computes
    eigenvalues. Other dimensions take the spectral abscissa directly.
    """
    if d != 4:
        return not (spectral_abscissa(kf, d, V, p) < 0.0)
    A = linear_matrix(kf, d, V, p)
    if not _finite(A):
        return True
    a1, a2, a3, a4 = char_poly(A)
    if a1 <= 0.0 or a2 <= 0.0 or a3 <= 0.0 or a4 <= 0.0:
        return True
    return a1 * a2 * a3 - a1 * a1 * a4 - a3 * a3 <= 0.0


@njit(cache=True)
def _brent(kf, dim, p, a, b, fa, fb, xtol, maxiter):
    """Brent's root of spectral_abscissa(V) on [a, b] with fa*fb < 0. Returns (root, iterations)."""
    c, fc = a, fa
    d = e = b - a
    for it in range(maxiter):
        if fb * fc > 0.0:
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * 2.220446049250313e-16 * abs(b) + 0.5 * xtol
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return b, it
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:
                pp = 2.0 * m * s
                q = 1.0 - s
            else:
                q = fa / fc
                r = fb / fc
                pp = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if pp > 0.0:
                q = -q
            else:
                pp = -pp
            if 2.0 * pp < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e = d
                d = pp / q
            else:
                d = m
                e = m
        else:
            d = m
            e = m
        a, fa = b, fb
        if abs(d) > tol:
            b += d
        else:
            b += tol if m > 0 else -tol
        fb = spectral_abscissa(kf, dim, b, p)
    return b, maxiter


@njit(cache=True)
def _refine(kf, d, p, a, b, xtol):
    """Root of the spectral abscissa in [a, b], where the stability test changed between a and b."""
    fa = spectral_abscissa(kf, d, a, p)
    fb = spectral_abscissa(kf, d, b, p)
    if fa == 0.0:
        return a, 0
    if fb == 0.0 or fa * fb > 0.0:
        # the two tests disagree only within rounding of a zero: the end point is the root
        return b, 0
    return _brent(kf, d, p, a, b, fa, fb, xtol, 200)


@njit(cache=True)
def critical_speed_search(kf, d, p, vmin, vmax, n_grid, xtol):
    """Lowest V in [vmin, vmax] where the spectral abscissa crosses zero upwards.

    The grid is scanned with ``hurwitz_unstable``; each stability change is refined by Brent's
    method on the spectral abscissa (eigenvalues), so the root is that of max Re(eig A(V)).

    Returns (code, v_crit, v_restab, iterations) with code CS_FOUND, CS_STABLE (stable over the
    whole range), CS_UNSTABLE (unstable over the whole range) or CS_RESTABILISES (unstable at
    vmin but restabilises; v_crit nan).
    v_restab is the next downward crossing above v_crit (nan if none in range).
    """
    h = (vmax - vmin) / (n_grid - 1)
    v_prev = vmin
    u_prev = hurwitz_unstable(kf, d, v_prev, p)
    v_crit = np.nan
    v_restab = np.nan
    iters = 0
    start_unstable = u_prev
    found = False
    for k in range(1, n_grid):
        v = vmin + k * h
        u = hurwitz_unstable(kf, d, v, p)
        if not found:
            if (not u_prev) and u:
                v_crit, it = _refine(kf, d, p, v_prev, v, xtol)
                iters += it
                found = True
            elif start_unstable and u_prev and (not u) and np.isnan(v_restab):
                v_restab, it = _refine(kf, d, p, v_prev, v, xtol)
                iters += it
        else:
            if u_prev and not u:
                v_restab, it = _refine(kf, d, p, v_prev, v, xtol)
                iters += it
                break
        v_prev = v
        u_prev = u
    if found:
        return CS_FOUND, v_crit, v_restab, iters
    if start_unstable:
        if np.isnan(v_restab):
            return CS_UNSTABLE, v_crit, v_restab, iters
        return CS_RESTABILISES, v_crit, v_restab, iters
    return CS_STABLE, v_crit, v_restab, iters


@njit(cache=True, parallel=True)
def critical_speed_batch(rhs, jac, zero_eq, lim, d, P, vmin, vmax, n_grid, xtol):
    """Critical speed [m/s] for each packed parameter row of P (nan where none in range)."""
    kf = _bind(rhs, jac, zero_eq, lim)
    n = P.shape[0]
    out = np.empty(n)
    codes = np.empty(n, dtype=np.int64)
    for k in prange(n):
        code, vc, vr, it = critical_speed_search(kf, d, P[k], vmin, vmax, n_grid, xtol)
        out[k] = vc
        codes[k] = code
    return out, codes


# --- entry points called from Python: the kernels as separate arguments (a tuple of function
# values cannot be typed at the Python boundary) ---------------------------------------------
@njit(cache=True)
def matrix_at(rhs, jac, zero_eq, lim, d, V, p):
    return linear_matrix(_bind(rhs, jac, zero_eq, lim), d, V, p)


@njit(cache=True)
def abscissa_at(rhs, jac, zero_eq, lim, d, V, p):
    return spectral_abscissa(_bind(rhs, jac, zero_eq, lim), d, V, p)


@njit(cache=True)
def search(rhs, jac, zero_eq, lim, d, p, vmin, vmax, n_grid, xtol):
    return critical_speed_search(_bind(rhs, jac, zero_eq, lim), d, p, vmin, vmax, n_grid, xtol)


@njit(cache=True)
def equilibrium_at(rhs, jac, zero_eq, lim, d, V, p):
    return equilibrium(_bind(rhs, jac, zero_eq, lim), d, V, p)


__all__ = ["equilibrium", "linear_matrix", "spectral_abscissa", "char_poly", "hurwitz_unstable",
           "critical_speed_search", "critical_speed_batch", "matrix_at", "abscissa_at", "search", "equilibrium_at"]
