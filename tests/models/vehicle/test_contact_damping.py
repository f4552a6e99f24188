"""The optional contact damping of the built-in Cooperrider vehicles (``D_contact``): a vertical
damper between each wheel and the rail. It must damp the wheelsets' bounce and roll by the
amounts a one-body estimate gives, leave the lateral dynamics (linear critical speed, hunting
amplitude) where the undamped contact has them, and be absent at its default 0."""

from __future__ import annotations

import numpy as np
import pytest

import railhopf as rh
from railhopf.simulation import IntegratorOptions, simulate

D_CONTACT = 8.5e4  # N s/m per wheel: ~5 % of critical damping of the bounce


def _params(**kw):
    return rh.load_preset("dytsi", model="cooperrider-car").replace(**kw)


def _mode(model, params, V, state_prefix, f_lo, f_hi):
    """(damping ratio, frequency [Hz]) of the mode in [f_lo, f_hi] Hz dominated by wheelset
    states ending in ``state_prefix`` (e.g. '.zd')."""
    J = model.jacobian(params, V, model.equilibrium_state(params, V))
    w, vec = np.linalg.eig(J)
    names = model.state_names
    best = None
    for k in range(len(w)):
        f = abs(w[k].imag) / (2 * np.pi)
        dom = names[int(np.argmax(np.abs(vec[:, k])))]
        if f_lo < f < f_hi and dom.startswith("ws") and dom.endswith(state_prefix):
            zeta = -w[k].real / abs(w[k])
            best = (zeta, f) if best is None or zeta < best[0] else best
    assert best is not None
    return best


def test_contact_damping_damps_bounce_and_roll_as_a_one_body_estimate():
    model = rh.get_model("cooperrider-car")
    p0, p1 = _params(), _params(D_contact=D_CONTACT)
    V = 100.0
    z0, f_bounce = _mode(model, p0, V, ".zd", 200, 300)
    r0, f_roll = _mode(model, p0, V, ".phid", 200, 300)
    assert z0 < 1e-4 and r0 < 5e-3  # DYTSI's Hertz contact: bounce and roll nearly undamped
    z1, _ = _mode(model, p1, V, ".zd", 200, 300)
    r1, _ = _mode(model, p1, V, ".phid", 200, 300)
    # one wheelset on its two contacts: zeta = 2 c / (2 m w) (bounce), 2 c a^2 / (2 I_x w) (roll)
    zb = D_CONTACT / (p1.m_w * 2 * np.pi * f_bounce)
    zr = D_CONTACT * p1.a ** 2 / (p1.Ix_w * 2 * np.pi * f_roll)
    # the primary suspension and the table's contact stiffness couple the modes: 10 %
    assert z1 - z0 == pytest.approx(zb, rel=0.1)
    assert r1 - r0 == pytest.approx(zr, rel=0.1)


def test_contact_damping_leaves_the_lateral_dynamics_alone():
    """Linear critical speed to 1e-5, hunting amplitude at 120 m/s to 0.5 % (the damped run with
    RK45, the integrator it is meant for)."""
    model = rh.get_model("cooperrider-car")
    p0, p1 = _params(), _params(D_contact=D_CONTACT)
    vc0 = rh.critical_speed(p0).critical_speed_ms
    vc1 = rh.critical_speed(p1).critical_speed_ms
    assert vc1 == pytest.approx(vc0, rel=1e-5)
    V = 120.0
    amp = []
    for p, method in ((p0, "DOP853"), (p1, "RK45")):
        x0 = model.equilibrium_state(p, V) + model.lateral_state(1e-4)
        tr = simulate(p, V, x0, 10.01, options=IntegratorOptions(rtol=1e-6, atol=1e-8, save_dt=0.01, method=method))
        assert tr.status == rh.Status.SUCCESS
        amp.append(np.abs(tr.states[tr.t_s >= 8.01, model.lateral_index]).max())
    assert amp[0] > 1e-3  # hunting
    assert amp[1] == pytest.approx(amp[0], rel=5e-3)
