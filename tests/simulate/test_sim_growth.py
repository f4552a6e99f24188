"""A small disturbance grows or decays at the real part of the critical eigenvalue.

Started on the real part of the critical eigenvector with |y| = 1e-8 m (so the flange stays out
of contact and the damper's quadratic term C2 v|v| is ~1e-6 of the linear one), the run is a
single oscillatory mode e^{sigma t} cos(omega t + phi): successive extrema of y have ratio
exp(sigma pi / omega) exactly, so a log-linear fit of the located extrema gives sigma, and the
Poincare times give omega. Independent reference: railhopf.linear.eigen (eigenvalues of A(V)).
"""

import numpy as np
import pytest

import railhopf as rh
from railhopf.simulation import IntegratorOptions, simulate

from helpers import survey


@pytest.mark.parametrize("speed_kmh", [150.0, 170.0])  # below and above Vc = 160 km/h
def test_growth_rate_equals_critical_eigenvalue(speed_kmh):
    params = survey()
    V = speed_kmh / 3.6
    ev = rh.eigen(params, [V])
    lam = ev.eigenvalues[0][0]
    vec = ev.eigenvectors[0][:, 0]
    x0 = 1e-8 * np.real(vec) / abs(vec[0])
    tr = simulate(params, V, x0, 4.0, options=IntegratorOptions(rtol=1e-11, atol=1e-20))
    assert tr.status.ok and tr.max_abs_y(1.0) < 1e-6
    sel = tr.lateral_extrema_t_s > 0.3  # the other modes (Re ~ -200 1/s) have died out after 0.3 s
    sigma = np.polyfit(tr.lateral_extrema_t_s[sel], np.log(np.abs(tr.lateral_extrema_m[sel])), 1)[0]
    assert np.sign(sigma) == np.sign(lam.real) == (1 if speed_kmh > 160 else -1)
    # residual nonlinearity (damper, ~3e-6 relative at this amplitude) and tolerance effects
    assert abs(sigma - lam.real) < 1e-4 * abs(lam.real)
    assert tr.dominant_frequency(0.9) == pytest.approx(abs(lam.imag) / (2 * np.pi), rel=1e-5)
