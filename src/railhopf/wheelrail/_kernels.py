"""Compiled kernels of the rigid wheel-rail contact search (``geometry`` is their only caller).

Pure functions on float64 arrays and scalars, SI units, no objects, no I/O, never raise: a
wheelset position where the search fails (no overlap of wheel and rail, the roll iteration does
not converge) is reported through the integer ``status`` output.

Frames (track, seen in the direction of travel): Y lateral, positive towards the right rail; Z
up, Z = 0 at the rails' highest points. The wheelset centre is at (y, zc), rolled by phi
(counter-clockwise: phi > 0 lifts the right wheel). A wheel profile point (s, F(s)) of side
sg (+1 right, -1 left) is at (Yw, Zw) = (sg (a + s), -(r0 + F(s))) in the wheelset frame and at

    Y = y + cos(phi) Yw - sin(phi) Zw,    Z = zc + sin(phi) Yw + cos(phi) Zw

in the track frame; its rail's profile coordinate is u = sg Y - Yr (the rail's origin at
Y = sg Yr). The vertical gap g = Z - (Zr(u) - ztop) is minimised over the wheel's points; the
wheelset's roll makes both wheels' minima equal (Newton on g_R(phi) - g_L(phi), whose derivative
is that of the gaps at their minimisers, by the envelope theorem), and its lift is that common
gap, so that both wheels touch.

Profiles arrive resampled on uniform grids (value, first and second derivative): wheel
(s0, hs, F, F1, F2), rail (u0, hu, Z, Z1, Z2).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# status codes of contact_search (geometry.py turns them into messages)
OK = 0
NO_OVERLAP = 1
NOT_CONVERGED = 2
AT_EDGE = 3

# per-side outputs, columns of ``out[side, i, :]``
O_S, O_U, O_Y, O_Z, O_R, O_SLOPE, O_FW1, O_FW2, O_ZR2, O_S2, O_U2, O_GAP2, O_SLOPE2, O_R2, O_FW2_2, O_ZR2_2 = range(16)
N_OUT = 16


@njit(cache=True, error_model="numpy")
def _interp(x0, h, v, x):
    """Linear interpolation on the uniform grid x0 + k h (clamped at the ends)."""
    t = (x - x0) / h
    n = v.shape[0]
    if t <= 0.0:
        return v[0]
    if t >= n - 1:
        return v[n - 1]
    k = int(t)
    w = t - k
    return v[k] + w * (v[k + 1] - v[k])


@njit(cache=True, error_model="numpy")
def _gaps(sg, y, zc, phi, a, r0, yr, ztop, s0, hs, F, u0, hu, Z, Z1, gap, dgap):
    """Vertical gap (and d gap / d phi) at every wheel point; +inf where off the rail.

    Returns the index of the smallest gap (-1 if no wheel point is above the rail)."""
    c = math.cos(phi)
    sn = math.sin(phi)
    umin = u0
    umax = u0 + hu * (Z.shape[0] - 1)
    best = -1
    gbest = np.inf
    for k in range(F.shape[0]):
        s = s0 + k * hs
        yw = sg * (a + s)
        zw = -(r0 + F[k])
        yy = y + c * yw - sn * zw
        zz = zc + sn * yw + c * zw
        u = sg * yy - yr
        if u < umin or u > umax:
            gap[k] = np.inf
            dgap[k] = 0.0
            continue
        g = zz - (_interp(u0, hu, Z, u) - ztop)
        gap[k] = g
        dz = c * yw - sn * zw
        dy = -sn * yw - c * zw
        dgap[k] = dz - _interp(u0, hu, Z1, u) * sg * dy
        if g < gbest:
            gbest = g
            best = k
    return best


@njit(cache=True, error_model="numpy")
def _refine(gap, k):
    """Sub-grid offset (in grid steps, |t| <= 0.5) and value of the parabola through k-1, k, k+1."""
    n = gap.shape[0]
    if k <= 0 or k >= n - 1:
        return 0.0, gap[k]
    g0 = gap[k - 1]
    g1 = gap[k]
    g2 = gap[k + 1]
    if not (math.isfinite(g0) and math.isfinite(g2)):
        return 0.0, g1
    curv = g0 - 2.0 * g1 + g2
    if curv <= 0.0:
        return 0.0, g1
    t = 0.5 * (g0 - g2) / curv
    if t > 0.5:
        t = 0.5
    elif t < -0.5:
        t = -0.5
    return t, g1 - 0.25 * (g0 - g2) * t


@njit(cache=True, error_model="numpy")
def _second_minimum(gap, k1, min_sep):
    """Index of the lowest local minimum of gap at least min_sep grid steps from k1 (-1: none)."""
    best = -1
    gb = np.inf
    n = gap.shape[0]
    for k in range(1, n - 1):
        if abs(k - k1) < min_sep:
            continue
        g = gap[k]
        if g < gb and g <= gap[k - 1] and g <= gap[k + 1]:
            gb = g
            best = k
    return best


@njit(cache=True, error_model="numpy")
def _side_min(sg, y, phi, a, r0, yr, ztop, s0, hs, F, u0, hu, Z, Z1, gap, dgap):
    """(refined minimum gap, its d/dphi, index, offset) of one wheel at roll phi (zc = 0)."""
    k = _gaps(sg, y, 0.0, phi, a, r0, yr, ztop, s0, hs, F, u0, hu, Z, Z1, gap, dgap)
    if k < 0:
        return np.inf, 0.0, -1, 0.0
    t, g = _refine(gap, k)
    return g, dgap[k], k, t


@njit(cache=True, error_model="numpy")
def contact_search(ys, wheel_par, rail_par, s0, hs, F, F1, F2, u0, hu, Z, Z1, Z2, min_sep, tol, max_iter,
                   phi_out, zc_out, out, status):
    """Rigid contact of a wheelset on a track at each lateral displacement ys[i].

    Parameters
    ----------
    ys : (n,) lateral displacements [m].
    wheel_par : (2, 3) per side (0 right, 1 left): (a, r0, n) -- tape circle's lateral distance
        from the wheelset centre and nominal radius [m], number of valid wheel samples.
    rail_par : (2, 3) per side: (Yr, ztop, n) -- rail origin's lateral distance from the track
        centre [m], height of the rail profile's top in its own coordinates [m], number of valid
        rail samples.
    s0, hs : (2,) wheel grids' origins and steps; F, F1, F2 : (2, nw) radius increase and its
        derivatives on them.
    u0, hu : (2,) rail grids; Z, Z1, Z2 : (2, nr) rail heights and derivatives.
    min_sep : int, grid steps between a primary and a secondary contact point.
    tol : float, tolerance on the roll angle [rad]; max_iter : Newton iterations.
    phi_out, zc_out : (n,) roll [rad] and height of the wheelset centre [m] (written).
    out : (2, n, N_OUT) per-side results (written; see the O_* columns).
    status : (n,) int (written).
    """
    nw = F.shape[1]
    gap = np.empty((2, nw))
    dgap = np.empty((2, nw))
    phi = 0.0
    sgs = (1.0, -1.0)
    for i in range(ys.shape[0]):
        y = ys[i]
        status[i] = NOT_CONVERGED
        converged = False
        ok = True
        for it in range(max_iter):
            gr, dr, kr, tr = _side_min(1.0, y, phi, wheel_par[0, 0], wheel_par[0, 1], rail_par[0, 0], rail_par[0, 1],
                                       s0[0], hs[0], F[0], u0[0], hu[0], Z[0], Z1[0], gap[0], dgap[0])
            gl, dl, kl, tl = _side_min(-1.0, y, phi, wheel_par[1, 0], wheel_par[1, 1], rail_par[1, 0], rail_par[1, 1],
                                       s0[1], hs[1], F[1], u0[1], hu[1], Z[1], Z1[1], gap[1], dgap[1])
            if kr < 0 or kl < 0:
                ok = False
                break
            f = gr - gl
            fp = dr - dl
            if not fp > 0.0:
                fp = wheel_par[0, 0] + wheel_par[1, 0]  # the levers: a safe slope when the derivative degenerates
            step = f / fp
            # a roll of more than 0.05 rad is not a wheelset on a track; keep a Newton step bounded
            if step > 0.01:
                step = 0.01
            elif step < -0.01:
                step = -0.01
            phi -= step
            if abs(step) < tol:
                converged = True
                break
        if not ok:
            status[i] = NO_OVERLAP
            for sd in range(2):
                for j in range(N_OUT):
                    out[sd, i, j] = np.nan
            phi_out[i] = np.nan
            zc_out[i] = np.nan
            phi = 0.0
            continue
        # final evaluation at the converged roll: gap arrays, contact points, secondary minima
        zc = 0.0
        edge = False
        for sd in range(2):
            sg = sgs[sd]
            k = _gaps(sg, y, 0.0, phi, wheel_par[sd, 0], wheel_par[sd, 1], rail_par[sd, 0], rail_par[sd, 1],
                      s0[sd], hs[sd], F[sd], u0[sd], hu[sd], Z[sd], Z1[sd], gap[sd], dgap[sd])
            t, g = _refine(gap[sd], k)
            # a contact on the first or last sample of a profile is where the data end, not a
            # contact of the real surfaces
            nvalid = int(wheel_par[sd, 2])
            uc = sg * (y + math.cos(phi) * sg * (wheel_par[sd, 0] + s0[sd] + k * hs[sd])
                       + math.sin(phi) * (wheel_par[sd, 1] + F[sd, k])) - rail_par[sd, 0]
            if k <= 0 or k >= nvalid - 1 or uc <= u0[sd] + hu[sd] or uc >= u0[sd] + hu[sd] * (rail_par[sd, 2] - 2):
                edge = True
            if sd == 0:
                zc = -g
            _fill(out, sd, i, sg, y, phi, wheel_par[sd, 0], wheel_par[sd, 1], rail_par[sd, 0], rail_par[sd, 1],
                  s0[sd], hs[sd], F[sd], F1[sd], F2[sd], u0[sd], hu[sd], Z[sd], Z1[sd], Z2[sd], k, t, 0)
            k2 = _second_minimum(gap[sd], k, min_sep)
            if k2 >= 0:
                t2, g2 = _refine(gap[sd], k2)
                _fill(out, sd, i, sg, y, phi, wheel_par[sd, 0], wheel_par[sd, 1], rail_par[sd, 0], rail_par[sd, 1],
                      s0[sd], hs[sd], F[sd], F1[sd], F2[sd], u0[sd], hu[sd], Z[sd], Z1[sd], Z2[sd], k2, t2, 1)
                out[sd, i, O_GAP2] = g2 - g
            else:
                for j in (O_S2, O_U2, O_GAP2, O_SLOPE2, O_R2, O_FW2_2, O_ZR2_2):
                    out[sd, i, j] = np.nan
        phi_out[i] = phi
        zc_out[i] = zc
        status[i] = (AT_EDGE if edge else OK) if converged else NOT_CONVERGED


@njit(cache=True, error_model="numpy")
def _fill(out, sd, i, sg, y, phi, a, r0, yr, ztop, s0, hs, F, F1, F2, u0, hu, Z, Z1, Z2, k, t, which):
    """Write the contact point k + t (grid units) of side sd: primary (which=0) or secondary (1)."""
    s = s0 + (k + t) * hs
    f = _interp(s0, hs, F, s)
    c = math.cos(phi)
    sn = math.sin(phi)
    yw = sg * (a + s)
    zw = -(r0 + f)
    yy = y + c * yw - sn * zw
    u = sg * yy - yr
    slope = _interp(u0, hu, Z1, u)
    if which == 0:
        out[sd, i, O_S] = s
        out[sd, i, O_U] = u
        out[sd, i, O_Y] = yy
        out[sd, i, O_Z] = _interp(u0, hu, Z, u) - ztop
        out[sd, i, O_R] = r0 + f
        out[sd, i, O_SLOPE] = slope
        out[sd, i, O_FW1] = _interp(s0, hs, F1, s)
        out[sd, i, O_FW2] = _interp(s0, hs, F2, s)
        out[sd, i, O_ZR2] = _interp(u0, hu, Z2, u)
    else:
        out[sd, i, O_S2] = s
        out[sd, i, O_U2] = u
        out[sd, i, O_SLOPE2] = slope
        out[sd, i, O_R2] = r0 + f
        out[sd, i, O_FW2_2] = _interp(s0, hs, F2, s)
        out[sd, i, O_ZR2_2] = _interp(u0, hu, Z2, u)
