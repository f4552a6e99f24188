"""The survey's parameter trends (Figs 6-11) on survey2012, through parameter studies.

Each parameter is scaled by 0.5, 1 and 2. Critical speeds are the linear ones
(railhopf.linear.critical_speed, eigenvalues: exact to 1e-9 m/s, so strict inequalities need
no tolerance); amplitudes are the steady max|y| of a down-sweep point at the reference speed
200 km/h, where survey2012 hunts (converged to rtol 1e-3, far below the differences tested,
which are > 5 %).
"""

from __future__ import annotations

import numpy as np
import pytest

import railhopf as rh
from railhopf.studies import parameter_study

from helpers import survey

REF = 200 / 3.6
SCALES = (0.5, 1.0, 2.0)


def _study(name):
    p = survey()
    v0 = getattr(p, name)
    st = parameter_study(p, name, [s * v0 for s in SCALES], [REF], direction="down", reference_speed=REF,
                         scheduler="serial")
    table = st.table()
    lin = np.array([r["linear_critical_speed_kmh"] for r in table])
    amp = np.array([r["amplitude_at_reference_m"] if r["hunting_at_reference"] else np.nan for r in table])
    # the linear column of the study is railhopf.linear.critical_speed of each value's parameters
    ref_lin = [rh.critical_speed(p.replace(**{name: s * v0})).critical_speed_kmh for s in SCALES]
    np.testing.assert_allclose(lin, ref_lin, rtol=1e-12)
    return lin, amp


def test_larger_Kr_smaller_amplitude_same_critical_speed():
    lin, amp = _study("Kr")
    assert np.all(np.diff(amp) < 0), amp
    # the rail stiffness acts only in flange contact, outside the linearisation at y = 0
    np.testing.assert_allclose(lin, lin[1], rtol=1e-12)


def test_smaller_delta_smaller_amplitude():
    lin, amp = _study("delta")
    assert np.all(np.diff(amp) > 0), amp  # values ascend: larger clearance, larger amplitude


@pytest.mark.parametrize("name", ["Cy", "Ky", "Kx"])
def test_larger_suspension_higher_critical_speed(name):
    lin, amp = _study(name)
    assert np.all(np.diff(lin) > 0), lin


def test_larger_conicity_lower_critical_speed_larger_amplitude():
    lin, amp = _study("conicity")
    assert np.all(np.diff(lin) < 0), lin
    hunting = amp[np.isfinite(amp)]
    assert hunting.size >= 2  # 0.2 and 0.4 hunt at 200 km/h; 0.1 (Vc ~ 227 km/h) does not
    assert np.all(np.diff(hunting) > 0), amp
