"""A scipy stand-in for ``railhopf.simulate._loop.flow`` (tests only).

Same signature and return convention as the compiled kernel; used to develop and cross-check
the continuation code against an independent integrator (scipy's DOP853 with terminal events
at the switching surfaces, so that every smooth piece is integrated separately).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from railhopf.model import _kernels as K


def flow(sys, x0, T, V, p, rtol, atol, h0, hmax, max_steps, switching, variational):
    d = K.state_dim(sys)
    ns = K.n_switch(sys) if switching else 0
    f = np.empty(d)
    J = np.empty((d, d))
    fv = np.empty(d)
    sv = np.empty(max(ns, 1))

    def aug(t, z):
        x = z[:d]
        K.rhs(sys, x, V, p, f)
        out = np.empty_like(z)
        out[:d] = f
        if variational:
            K.jac(sys, x, V, p, J)
            K.dfdV(sys, x, V, p, fv)
            Phi = z[d:d + d * d].reshape(d, d)
            out[d:d + d * d] = (J @ Phi).ravel()
            out[d + d * d:] = J @ z[d + d * d:] + fv
        return out

    def mk(i):
        def ev(t, z):
            K.switch_values(sys, z[:d], p, sv)
            return sv[i]
        ev.terminal = True
        return ev

    def dy(t, z):
        K.rhs(sys, z[:d], V, p, f)
        return f[0]

    z = np.concatenate([np.asarray(x0, float), np.eye(d).ravel(), np.zeros(d)]) if variational \
        else np.asarray(x0, float).copy()
    t = 0.0
    ymax = ymin = z[0]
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
                ymax = max(ymax, ze[0])
                ymin = min(ymin, ze[0])
        z = sol.y[:, -1].copy()
        ymax = max(ymax, z[0])
        ymin = min(ymin, z[0])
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
            return (1, z[:d], np.full((d, d), np.nan), np.full(d, np.nan), ymax, ymin, nacc, 0, nrhs, nsw)
    x = z[:d].copy()
    if variational:
        Phi = z[d:d + d * d].reshape(d, d).copy()
        s = z[d + d * d:].copy()
    else:
        Phi = np.full((d, d), np.nan)
        s = np.full(d, np.nan)
    return (0, x, Phi, s, ymax, ymin, nacc, 0, nrhs, nsw)
