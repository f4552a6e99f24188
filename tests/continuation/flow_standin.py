"""A scipy stand-in for ``railhopf.compiled.integrator.flow`` (tests only).

Takes the model instead of its compiled-argument block, otherwise the same signature and return
convention as the compiled kernel (the extremes of tracked components other than the lateral
channel are not located: NaN); used to develop and cross-check
the continuation code against an independent integrator (scipy's DOP853 with terminal events
at the switching surfaces, so that every smooth piece is integrated separately).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp


def flow(model, x0, T, V, p, rtol, atol, h0, hmax, max_steps, switching, variational):
    K = model.kernels
    d = model.dim
    ns = model.n_surfaces if switching else 0
    il = model.lateral_index
    f = np.empty(d)
    J = np.empty((d, d))
    fv = np.empty(d)
    sv = np.empty(max(ns, 1))

    def aug(t, z):
        x = np.ascontiguousarray(z[:d])
        K.rhs(x, V, p, f)
        out = np.empty_like(z)
        out[:d] = f
        if variational:
            K.jac(x, V, p, J)
            K.dfdV(x, V, p, fv)
            Phi = z[d:d + d * d].reshape(d, d)
            out[d:d + d * d] = (J @ Phi).ravel()
            out[d + d * d:] = J @ z[d + d * d:] + fv
        return out

    def mk(i):
        def ev(t, z):
            K.switch_values(np.ascontiguousarray(z[:d]), p, sv)
            return sv[i]
        ev.terminal = True
        return ev

    def dy(t, z):
        K.rhs(np.ascontiguousarray(z[:d]), V, p, f)
        return f[il]

    z = np.concatenate([np.asarray(x0, float), np.eye(d).ravel(), np.zeros(d)]) if variational \
        else np.asarray(x0, float).copy()
    t = 0.0
    ymax = ymin = z[il]
    nsw = 0
    nrhs = 0
    nacc = 0
    while t < T:
        evs = [mk(i) for i in range(ns)] + [dy]
        sol = solve_ivp(aug, (t, T), z, method="DOP853", rtol=rtol, atol=atol, events=evs)
        nrhs += sol.nfev
        nacc += sol.t.size
        for k in range(ns + 1):
            for ze in sol.y_events[k]:
                ymax = max(ymax, ze[il])
                ymin = min(ymin, ze[il])
        z = sol.y[:, -1].copy()
        ymax = max(ymax, z[il])
        ymin = min(ymin, z[il])
        if sol.status == 1:
            # step a hair past the surface so that the restarted event is not re-triggered at t0
            tn = sol.t[-1]
            eps = 1e-12 * max(1.0, T)
            if tn + eps >= T:
                break
            s2 = solve_ivp(aug, (tn, tn + eps), z, method="DOP853", rtol=rtol, atol=atol)
            z = s2.y[:, -1].copy()
            t = tn + eps
            nsw += 1
        elif sol.status == 0:
            t = T
        else:
            return (1, z[:d], np.full((d, d), np.nan), np.full(d, np.nan), ymax, ymin, nacc, 0, nrhs, nsw,
                    _tail(model, ymax, ymin))
    x = z[:d].copy()
    if variational:
        Phi = z[d:d + d * d].reshape(d, d).copy()
        s = z[d + d * d:].copy()
    else:
        Phi = np.full((d, d), np.nan)
        s = np.full(d, np.nan)
    return (0, x, Phi, s, ymax, ymin, nacc, 0, nrhs, nsw, _tail(model, ymax, ymin))


def _tail(model, ymax, ymin):
    tail = np.full((model.tracked.size, 2), np.nan)
    tail[0] = ymax, ymin
    return tail
