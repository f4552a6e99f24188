"""The quasi-Newton corrector (newton_reuse) against exact Newton on the same single-shooting equations."""

from __future__ import annotations

import numpy as np

from railhopf.continuation import continue_hunting, cycle_problem
from railhopf.continuation.newton import newton, newton_reuse
from railhopf.continuation.po import SingleShooting
from railhopf.continuation.shooting import IntegratorSettings, evaluate, flow_counts

from helpers import survey


def _cycle_and_neighbour():
    br = continue_hunting(survey(), vmin=100 / 3.6, vmax=260 / 3.6)
    k = int(np.argmin(np.abs(br.speed_kmh - 200.0)))
    pr = cycle_problem(survey())
    z = np.concatenate([br.x0[k], [br.period_s[k], br.values[k]]])
    z_nb = np.concatenate([br.x0[k + 1], [br.period_s[k + 1], br.values[k + 1]]])
    return pr, z, z_nb


def test_reuse_converges_to_the_exact_newton_solution_with_fewer_variational_flows():
    pr, z, z_nb = _cycle_and_neighbour()
    st = IntegratorSettings()
    S = pr.z_scale
    J_nb = evaluate(pr, z_nb, st).jacobian  # the Jacobian of the next cycle on the branch
    c = np.zeros(6)
    c[-1] = 1.0  # the speed fixed at the cycle's own speed
    guess = z + 1e-3 * S * np.array([1.0, 0.0, -1.0, 0.5, 0.3, 0.0])
    n0 = flow_counts()
    exact = newton(SingleShooting(pr, st), guess, c, z[-1])
    n1 = flow_counts()
    quasi = newton_reuse(SingleShooting(pr, st), guess, c, z[-1], J_nb)
    n2 = flow_counts()
    assert exact.converged and quasi.converged, (exact.reason, quasi.reason)
    # both stop at a scaled update below 1e-9; the cycle is the same to that tolerance
    np.testing.assert_allclose(quasi.z / S, exact.z / S, atol=1e-8)
    np.testing.assert_allclose(quasi.z / S, z / S, atol=1e-8)
    # the monodromy returned belongs to the returned point: the integrator is deterministic, so
    # evaluating that point again gives the same matrix bit for bit
    np.testing.assert_array_equal(quasi.ev.monodromy, evaluate(pr, quasi.z, st).monodromy)
    # the point of the reuse: plain flows for the iterations, one or two variational ones
    assert n2[1] - n1[1] <= 2 < n1[1] - n0[1]


def test_plain_mode_returns_the_cycle_without_monodromy():
    pr, z, z_nb = _cycle_and_neighbour()
    st = IntegratorSettings()
    c = np.zeros(6)
    c[-1] = 1.0
    guess = z + 1e-4 * pr.z_scale * np.array([1.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    J_nb = evaluate(pr, z_nb, st).jacobian
    n0 = flow_counts()
    res = newton_reuse(SingleShooting(pr, st), guess, c, z[-1], J_nb, check=False)
    n1 = flow_counts()
    assert res.converged
    assert n1[1] == n0[1]  # no variational flow at all
    assert np.isnan(res.ev.monodromy).all()
    # converged by the quasi-Newton criterion alone (update below 1e-9, no exact check): the
    # cycle agrees with the branch's to 1e-8 scaled
    np.testing.assert_allclose(res.z / pr.z_scale, z / pr.z_scale, atol=1e-8)


def test_restarts_reach_the_same_cycle_on_plain_flows():
    """With a poor reused Jacobian (a cycle 60 km/h away) the first variational check does not
    confirm convergence. With restarts the corrector takes that exact update and goes on with
    plain flows from its Jacobian; without, exact Newton takes over. Same cycle, fewer
    variational flows with restarts."""
    br = continue_hunting(survey(), vmin=100 / 3.6, vmax=260 / 3.6)
    k = int(np.argmin(np.abs(br.speed_kmh - 200.0)))
    far = int(np.argmin(np.abs(br.speed_kmh - 140.0)))
    pr = cycle_problem(survey())
    st = IntegratorSettings()
    S = pr.z_scale
    z = np.concatenate([br.x0[k], [br.period_s[k], br.values[k]]])
    J_far = evaluate(pr, np.concatenate([br.x0[far], [br.period_s[far], br.values[far]]]), st).jacobian
    c = np.zeros(6)
    c[-1] = 1.0
    guess = z + 1e-1 * S * np.array([1.0, 0.0, -1.0, 0.5, 0.3, 0.0])
    runs = {}
    for restarts in (0, 3):
        n0 = flow_counts()
        res = newton_reuse(SingleShooting(pr, st), guess, c, z[-1], J_far, restarts=restarts)
        n1 = flow_counts()
        assert res.converged, res.reason
        runs[restarts] = (res, n1[1] - n0[1], n1[0] - n0[0])
    for res, _, _ in runs.values():
        np.testing.assert_allclose(res.z / S, z / S, atol=1e-8)
        np.testing.assert_array_equal(res.ev.monodromy, evaluate(pr, res.z, st).monodromy)
    # measured: 3 variational + 7 plain flows with restarts, 5 + 1 without
    assert runs[3][1] < runs[0][1] and runs[3][2] > runs[0][2], {r: v[1:] for r, v in runs.items()}
