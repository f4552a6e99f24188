"""Linear stability: critical speed, Klingel's kinematic limit, calibration, survey trends."""

import math

import numpy as np
import pytest

import railhopf as rh

from helpers import survey


def test_survey2012_critical_speed_is_160_kmh():
    r = rh.critical_speed(survey())
    assert r.status is rh.Status.SUCCESS and r.kind == "hopf"
    assert abs(r.critical_speed_kmh - 160.0) < 0.01  # the tolerance
    # at the root the spectral abscissa vanishes (Brent to 1e-9 m/s; slope ~0.1 1/s per m/s)
    assert abs(rh.spectral_abscissa(survey(), r.critical_speed_ms)) < 1e-8
    # just below stable, just above unstable
    assert rh.spectral_abscissa(survey(), r.critical_speed_ms - 1e-3) < 0 < rh.spectral_abscissa(survey(), r.critical_speed_ms + 1e-3)
    assert r.frequency_hz == pytest.approx(abs(r.eigenvalue.imag) / (2 * math.pi))
    assert r.wavelength_m == pytest.approx(r.critical_speed_ms / r.frequency_hz)


def test_critical_speed_agrees_with_dense_eigenvalue_scan():
    # independent of the Hurwitz scan + Brent: a dense grid of numpy eigenvalues brackets it
    p = survey()
    V = np.linspace(44.40, 44.50, 1001)  # 1e-4 m/s spacing
    s = np.array([np.linalg.eigvals(rh.linear_matrix(p, v)).real.max() for v in V])
    k = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0))[0]
    vc = rh.critical_speed(p).critical_speed_ms
    assert V[k] <= vc <= V[k + 1]


@pytest.mark.parametrize("variant", rh.VARIANTS)
def test_kinematic_limit_klingel(variant):
    """No suspension, no gravity stiffness, rigid creep: Klingel's kinematic oscillation.

    omega = V sqrt(lam / (a R0 (1 + R0 lam / a))); the roll-rate term of the lateral creepage
    gives the (1 + R0 lam / a) factor. The frequency error falls like 1/f^2 and the real part
    like 1/f as the creep coefficients f11 = f33 = f grow.
    """
    base = survey().replace(Ky=0, Kx=0, Cy=0, C1=0, C2=0, C3=0, C4=0, f12=0, f22=0, axle_load=0, variant=variant)
    V = 40.0
    w = V * math.sqrt(base.conicity / (base.a * base.R0 * (1 + base.R0 * base.conicity / base.a)))
    errs, reals = [], []
    for f in (1e8, 1e9, 1e10):
        ev = np.linalg.eigvals(rh.linear_matrix(base.replace(f11=f, f33=f), V))
        k = np.argmin(np.abs(np.abs(ev.imag) - w) + np.abs(ev.real))
        errs.append(abs(abs(ev[k].imag) - w) / w)
        reals.append(abs(ev[k].real))
    assert errs[-1] < 1e-7
    assert reals[-1] < 1e-2
    # measured orders: log10 ratio per decade of f
    assert math.log10(errs[0] / errs[1]) == pytest.approx(2.0, abs=0.05)
    assert math.log10(reals[0] / reals[1]) == pytest.approx(1.0, abs=0.05)


def test_yang_ahmadian_variant_differs_and_comparison_is_consistent():
    cmp = rh.compare_variants(survey())
    g, ya = cmp["gyroscopic"], cmp["yang-ahmadian"]
    assert g.status.ok and ya.status.ok
    assert cmp["difference_kmh"] == pytest.approx(g.critical_speed_kmh - ya.critical_speed_kmh)
    assert abs(cmp["difference_kmh"]) > 10.0  # the gyroscopic term is not negligible here
    # G = 0 by setting I_wy = I_wx in the gyroscopic variant must equal the Yang-Ahmadian model
    p = survey().replace(I_wy=survey().I_wx)
    assert rh.critical_speed(p).critical_speed_ms == pytest.approx(ya.critical_speed_ms, rel=1e-10)


def test_calibration_reproduces_preset_Kx():
    p = survey()
    c = rh.calibrate(p.replace(Kx=5e5), "Kx", rh.kmh_to_ms(160.0), bounds=(2e5, 3e6))
    # the preset's 9.0611e5 is this root rounded to 5 significant digits
    assert c.value == pytest.approx(9.0611e5, rel=1e-4)
    assert abs(c.achieved_speed_ms - rh.kmh_to_ms(160.0)) < 1e-6


def test_calibration_unreachable_target_is_a_clear_error():
    with pytest.raises(rh.ParameterError, match="not reachable by varying Cy"):
        rh.calibrate(survey(), "Cy", rh.kmh_to_ms(1000.0), bounds=(1e3, 2e4))


@pytest.mark.parametrize("name", ["Cy", "Ky", "Kx"])
def test_critical_speed_rises_with_suspension(name):
    p = survey()
    v = getattr(p, name)
    vc = [rh.critical_speed(p.replace(**{name: v * s})).critical_speed_ms for s in (0.7, 1.0, 1.5)]
    assert vc[0] < vc[1] < vc[2]


def test_critical_speed_falls_with_conicity():
    p = survey()
    vc = [rh.critical_speed(p.replace(conicity=c)).critical_speed_ms for c in (0.15, 0.2, 0.3)]
    assert vc[0] > vc[1] > vc[2]


@pytest.mark.parametrize("name", ["Kr", "delta"])
def test_Kr_and_delta_do_not_move_the_linear_critical_speed(name):
    # they act only outside the dead zone |y| > delta: A(V) at the origin does not contain them
    p = survey()
    v0 = rh.critical_speed(p).critical_speed_ms
    for s in (0.5, 2.0):
        assert rh.critical_speed(p.replace(**{name: getattr(p, name) * s})).critical_speed_ms == v0


def test_stable_and_unstable_everywhere_are_statuses():
    p = survey()
    r = rh.critical_speed(p, vmin=1.0, vmax=40.0)
    assert r.status is rh.Status.NOT_FOUND and r.stable_everywhere and math.isnan(r.critical_speed_ms)
    r = rh.critical_speed(p, vmin=50.0, vmax=60.0)
    assert r.status is rh.Status.NOT_FOUND and r.unstable_everywhere


def test_critical_speed_map_matches_pointwise_solves():
    p = survey()
    kx = np.array([6e5, 9.0611e5, 1.5e6])
    cy = np.array([2e3, 5e3])
    m = rh.critical_speed_map(p, "Kx", kx, "Cy", cy)
    for i, a in enumerate(kx):
        for j, b in enumerate(cy):
            ref = rh.critical_speed(p.replace(Kx=a, Cy=b)).critical_speed_ms
            assert m.critical_speed_ms[i, j] == pytest.approx(ref, abs=2e-6)  # map uses xtol 1e-6
    # a map over a parameter entering the derived axle load W must recompute it
    m2 = rh.critical_speed_map(p, "m_w", np.array([1200.0, 1800.0]), "Kx", kx[:1])
    ref = rh.critical_speed(p.replace(m_w=1800.0, Kx=kx[0])).critical_speed_ms
    assert m2.critical_speed_ms[1, 0] == pytest.approx(ref, abs=2e-6)


def test_eigen_result_sorted_and_consistent():
    p = survey()
    r = rh.eigen(p, [30.0, 44.4444, 60.0])
    assert r.eigenvalues.shape == (3, 4)
    for k, v in enumerate(r.speeds_ms):
        A = rh.linear_matrix(p, v)
        for j in range(4):
            lam, vec = r.eigenvalues[k, j], r.eigenvectors[k, :, j]
            assert np.linalg.norm(A @ vec - lam * vec) < 1e-9 * np.abs(A).max()
        assert np.all(np.diff(r.eigenvalues[k].real) <= 1e-12)
