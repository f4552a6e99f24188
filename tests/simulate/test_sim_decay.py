"""A motion that has decayed to rounding level must not make the integrator crawl.

Below the critical speed a disturbance decays to ~1e-16; the switching surface psid = 0 is then
crossed by rounding noise. An earlier version located each such 'crossing' and took millions of
steps for 30 s (a hang in practice). The bound below is ~20x the steps the run needs.
"""

import numpy as np

from railhopf.simulation import simulate

from helpers import survey


def test_decayed_motion_does_not_stall():
    p = survey()
    tr = simulate(p, 140 / 3.6, (0.0182, 0.0, 0.0, 0.0), 60.0)
    assert tr.status.ok
    assert np.abs(tr.states[-1]).max() < 1e-8  # it did decay (stable centred run at 140 km/h)
    assert tr.stats.n_accepted + tr.stats.n_rejected < 100_000
