"""Independent reference solutions with scipy.integrate.solve_ivp for the simulate tests.

The right-hand side is ``tests/helpers.rhs_python`` (the model written again in plain Python).
solve_ivp does not know about the kinks of the vector field at y = +-delta and psid = 0, so the
reference restarts the integration at every crossing: each crossing is an event (terminal),
located by scipy's own root finder on its dense output, and the next piece starts there. Within
a piece the vector field is smooth, so DOP853 keeps its order.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from helpers import rhs_python


def _events(params, last=None, last_dir=0):
    """Terminal events at the three surfaces. The surface crossed at the restart point (``last``,
    crossed with slope sign ``last_dir``) only watches for the crossing back, because it is zero
    at the start of the new piece and would otherwise fire at once."""
    d = params.delta

    def e0(t, x):
        return x[0] - d

    def e1(t, x):
        return x[0] + d

    def e2(t, x):
        return x[3]

    evs = [e0, e1, e2]
    for k, e in enumerate(evs):
        e.terminal = True
        e.direction = -last_dir if k == last else 0
    return evs


def scipy_reference(params, speed, x0, duration, t_eval=None, rtol=1e-12, atol=1e-14, restart=True,
                    speed_rate=0.0, fine=None):
    """(times, states (n, 4), crossing times, nfev) of the run; ``t_eval`` sample times (sorted).

    With ``restart=False`` a single plain solve_ivp call (what a user would write).
    ``fine=(t_a, t_b, h)``: steps of at most h in [t_a, t_b) (solve_ivp looks for events only at
    its step ends, so a flange touch shorter than its steps needs them there).
    """
    def fun(t, x):
        return rhs_python(params, speed + speed_rate * t, x)

    if not restart:
        sol = solve_ivp(fun, (0.0, duration), np.asarray(x0, float), method="DOP853", rtol=rtol, atol=atol,
                        t_eval=t_eval)
        return sol.t, sol.y.T, np.array([]), sol.nfev
    t = 0.0
    x = np.asarray(x0, float)
    ts, xs, cross = [], [], []
    nfev = 0
    last, last_dir = None, 0
    t_eval = None if t_eval is None else np.asarray(t_eval, float)
    while t < duration:
        t_end, max_step = duration, np.inf
        if fine is not None:
            t_end = min([b for b in fine[:2] if b > t] + [duration])
            if fine[0] <= t < fine[1]:
                max_step = fine[2]
        # a sample exactly at a restart time belongs to the piece that ends there
        te = None if t_eval is None else t_eval[((t_eval > t) | (not ts) & (t_eval >= t)) & (t_eval <= t_end)]
        sol = solve_ivp(fun, (t, t_end), x, method="DOP853", rtol=rtol, atol=atol,
                        events=_events(params, last, last_dir), t_eval=te, max_step=max_step,
                        dense_output=fine is not None)
        nfev += sol.nfev
        if len(sol.t):
            ts.append(np.asarray(sol.t))
            xs.append(np.asarray(sol.y).T)
        if sol.status == 0 and t_end < duration:  # the end of a piece of the window, no crossing
            t, x, last, last_dir = t_end, sol.sol(t_end), None, 0  # (sol.y holds only t_eval)
            continue
        if sol.status != 1:
            break
        hits = [(ev[0], k) for k, ev in enumerate(sol.t_events) if ev.size]
        tc, k = min(hits)
        xc = sol.y_events[k][0]
        # slope of the crossed switching function: sign of d/dt (y -+ delta) = yd, or of psidd
        slope = fun(tc, xc)[0] if k < 2 else fun(tc, xc)[3]
        cross.append(tc)
        t, x, last, last_dir = tc, xc, k, (1 if slope > 0 else -1)
    return np.concatenate(ts), np.concatenate(xs), np.array(cross), nfev
