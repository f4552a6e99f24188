"""Equivalent conicity: closed forms, an ODE integration, and the EN 15302 reference cases E1-E9."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from railhopf.errors import ParameterError
from railhopf.results import Status
from railhopf.wheelrail.conicity import ConicityOptions, equivalent_conicity

from ._data import shared_file

#: the y grids of the tabulated Delta r functions [mm] (data README; 0.1 mm steps)
GRIDS = {"E1": (-6.8, 6.8), "E2": (-6.8, 6.8), "E3": (-6.8, 6.8), "E4": (-7.1, 7.1), "E5": (-6.8, 6.8),
         "E6": (-6.9, 6.8), "E7": (-6.8, 6.7), "E8": (-7.1, 7.0), "E9": (-6.8, 6.8)}


def load_case(case):
    d = np.array(shared_file("conicity", f"dr_ce_{case}.dat").read_text().split(), dtype=float)
    lo, hi = GRIDS[case]
    y = np.linspace(lo, hi, d.size)
    assert y[1] - y[0] == pytest.approx(0.1, abs=1e-12)
    ref = np.loadtxt(shared_file("conicity", f"ben_{case}.dat"))
    return y * 1e-3, d * 1e-3, ref


def test_cone_is_its_own_conicity():
    # Delta r = 2 lambda y: the integrand is constant in theta, so the midpoint rule is exact; what
    # remains is the turning point's tolerance xtol = 1e-12 m, relative 1e-9 of a 1 mm amplitude
    y = np.linspace(-0.01, 0.01, 41)
    res = equivalent_conicity(y, 2 * 0.2 * y, [0.001, 0.004, 0.0099])
    np.testing.assert_allclose(res.tan_gamma_e, 0.2, rtol=1e-9)
    # Klingel's wavelength L = 2 pi sqrt(e0 r0 / lambda): factor 2 pi / sqrt(lambda)
    np.testing.assert_allclose(res.wavelength_factor, 2 * math.pi / math.sqrt(0.2), rtol=1e-9)
    assert res.equilibrium_m == pytest.approx(0.0, abs=1e-15)


def test_duffing_delta_r_against_elliptic_integral():
    # Delta r = 2 (k1 y + k3 y^3) / 1: y'' + (k1 y + k3 y^3) / (e0 r0) = 0 has the period
    # 4 K(m) / sqrt(k1 + k3 A^2) (m = k3 A^2 / (2 (k1 + k3 A^2))) in units of sqrt(e0 r0);
    # tan(gamma_e) = (2 pi / L)^2. Delta r sampled every 0.01 mm: the linear interpolation
    # error of the cubic term is k3 y h^2 / 4 ~ 1e-7 relative; 1e-5 bounds it
    k1, k3 = 0.15, 4.0e3
    y = np.linspace(-0.008, 0.008, 1601)
    amps = np.array([0.001, 0.003, 0.006])
    res = equivalent_conicity(y, 2 * (k1 * y + k3 * y**3), amps)
    w2 = k1 + k3 * amps**2
    m = k3 * amps**2 / (2 * w2)
    period = 4 * ellipk(m) / np.sqrt(w2)
    np.testing.assert_allclose(res.tan_gamma_e, (2 * math.pi / period) ** 2, rtol=1e-5)
    assert res.tan_gamma_e[-1] > 1.5 * k1  # the cubic really matters at 6 mm


def test_asymmetric_delta_r_against_ode_integration():
    # an asymmetric wheelset: Delta r(0) = 1 mm, curved; integrate y'' = -Delta r / (2 e0 r0)
    # from the left turning point with scipy (rtol 1e-11) and take the wavelength between two
    # left turning points; the quadrature and this integration are independent. 1e-6 relative
    # covers the ODE tolerance and the 0.01 mm sampling of Delta r (error ~ q h^2 / 8 / Delta r)
    e0r0 = 0.75 * 0.46
    y = np.linspace(-0.008, 0.008, 1601)
    lam, q, c = 0.2, 20.0, 0.001

    def dr(v):
        return 2 * lam * v + q * v * v + c

    res = equivalent_conicity(y, dr(y), [0.002, 0.004])
    for k in range(2):
        y1, y2 = res.y_turn_m[k]
        assert y2 - y1 == pytest.approx(2 * res.amplitude_m[k], rel=1e-12)

        def rhs(x, s):
            return [s[1], -dr(s[0]) / (2 * e0r0)]

        def turn(x, s):
            return s[1]

        # the right turning point (velocity crossing zero downwards) after half a wavelength: the
        # motion is time-reversible, so the way back takes as long
        turn.direction = -1.0
        turn.terminal = True
        sol = solve_ivp(rhs, (0, 200), [y1, 0.0], events=turn, rtol=1e-11, atol=1e-14, method="DOP853")
        wavelength = 2 * sol.t_events[0][0]
        # the orbit reaches y2: a true cycle. Our y2 is on the piecewise-linear Delta r, whose error
        # q h^2 / 8 = 2.5e-10 shifts the turning point by ~2e-9 m; 1e-8 bounds it
        assert sol.y_events[0][0][0] == pytest.approx(y2, abs=1e-8)
        assert res.tan_gamma_e[k] == pytest.approx(e0r0 * (2 * math.pi / wavelength) ** 2, rel=1e-6)
    # the equilibrium is the zero of Delta r: y0 = (-lam + sqrt(lam^2 - q c)) / q
    assert res.equilibrium_m == pytest.approx((-lam + math.sqrt(lam * lam - q * c)) / q, abs=1e-8)


def test_flat_delta_r_has_zero_conicity_and_out_of_range_is_a_status():
    # a wheelset free to drift in |y| < 1 mm: infinite wavelength
    y = np.linspace(-0.005, 0.005, 101)
    d = 2 * 0.1 * np.sign(y) * np.maximum(np.abs(y) - 0.001, 0.0)
    res = equivalent_conicity(y, d, [0.0005, 0.002, 0.006])
    assert res.tan_gamma_e[0] == 0.0 and res.status[0] is Status.SUCCESS
    assert 0 < res.tan_gamma_e[1] < 0.1
    assert math.isnan(res.tan_gamma_e[2]) and res.status[2] is Status.NOT_FOUND
    assert "wider than the Delta r range" in res.reasons[2]


def test_bad_input_raises():
    y = np.linspace(-1e-3, 1e-3, 5)
    with pytest.raises(ParameterError, match="amplitudes"):
        equivalent_conicity(y, y, [0.0])
    with pytest.raises(ParameterError, match="does not increase"):
        equivalent_conicity(y[::-1], y, [1e-4])
    with pytest.raises(ParameterError, match="finite"):
        equivalent_conicity(y, np.full(5, np.nan), [1e-4])
    with pytest.raises(ParameterError, match="n_quadrature"):
        ConicityOptions(n_quadrature=10)


@pytest.mark.parametrize("case", ["E1", "E2", "E3", "E4", "E6", "E7", "E8", "E9"])
def test_en15302_reference_cases(case):
    y, d, ref = load_case(case)
    res = equivalent_conicity(y, d, ref[:, 0] * 1e-3)
    ok = np.isfinite(res.tan_gamma_e)
    # every amplitude whose cycle fits in the tabulated Delta r is computed: for the symmetric
    # cases that is up to 6.7 mm (6.8 mm would need the table's last point as a turning point)
    assert ok.sum() >= 42
    # the references are printed to 3 decimals (rounding 5e-4); 1e-3 is the brief's bound, and
    # an independent implementation reaches 7e-4 (we: <= 7.1e-4, E3 at 3.8 mm)
    err = np.abs(res.tan_gamma_e[ok] - ref[ok, 1])
    assert err.max() < 1e-3, f"{case}: max |error| {err.max():.2e} at {ref[ok, 0][np.argmax(err)]} mm"
    # beyond the table the status says why instead of a number
    assert all(s is Status.NOT_FOUND for s, good in zip(res.status, ok) if not good)


def test_en15302_e5_tabulated_delta_r_is_a_staircase():
    y, d, ref = load_case("E5")
    res = equivalent_conicity(y, d, ref[:, 0] * 1e-3)
    ok = np.isfinite(res.tan_gamma_e)
    err = np.abs(res.tan_gamma_e[ok] - ref[ok, 1])
    # the tabulated E5 differs from E1 + 1 mm (a left wheel 1 mm smaller in radius) by a
    # staircase of +-0.17 mm: this moves tan(gamma_e) by up to 0.0062 (1.5 mm), still far inside
    # the standard's tolerance min(0.05, 0.5 tan(gamma_e)) = 0.05
    assert err.max() < 0.007
    assert np.all(np.abs(res.tan_gamma_e[ok] - ref[ok, 1]) <= np.minimum(0.05, 0.5 * ref[ok, 1]))
    # the reference itself is consistent with the smooth Delta r of the same wheels: E1's Delta r
    # plus the 1 mm radius difference reproduces it within the 1e-3 of the other cases (6e-4)
    y1, d1, _ = load_case("E1")
    smooth = equivalent_conicity(y1, d1 + 1e-3, ref[:, 0] * 1e-3)
    ok1 = np.isfinite(smooth.tan_gamma_e)
    assert ok1.sum() >= 40
    assert np.abs(smooth.tan_gamma_e[ok1] - ref[ok1, 1]).max() < 1e-3
