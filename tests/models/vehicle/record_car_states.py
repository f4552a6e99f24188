"""Record the start states that the car's long validations begin from (car_states.json).

The validations against DYTSI and the car's pitchfork follow motion that takes minutes of
simulation to reach (a down-sweep from 130 m/s, a ramp from the 100 m/s cycle, a branch of cycles
followed to its branch point). The tests start from states this script records on that same
path, so that each test runs only the part it checks. Run it again when the car's model or the
integrator changes the motion (the tests then fail against DYTSI's numbers if it moved):

    python tests/models/vehicle/record_car_states.py [down_sweep] [asymmetric_70] [pitchfork]

Each section replaces its entry in car_states.json; the file records the railhopf version and
date of each.
"""

from __future__ import annotations

import datetime
import json
import sys
from pathlib import Path

import numpy as np

import railhopf
from railhopf.continuation import ContinuationOptions, cycle_problem
from railhopf.continuation.cycles import _cycle_from_ramp, continue_cycles
from railhopf.models.params import load_preset
from railhopf.models.vehicle.builder import CONTINUATION_DEFAULTS
from railhopf.simulation import IntegratorOptions, simulate, steady_state

OUT = Path(__file__).resolve().parent / "data" / "car_states.json"

#: speeds [m/s] of DYTSI's down-sweep whose entry state (the final state of the speed above) is kept
DOWN_SWEEP_ENTRIES = (100.0, 68.0, 56.0)


def _car():
    return load_preset("dytsi", model="cooperrider-car")


def down_sweep() -> dict:
    """DYTSI's down-sweep protocol (tests' ``_dytsi_protocol_run``): from the 1e-4 m offset at
    130 m/s, 2 m/s steps down, each 10.01 s at rtol 1e-6 / atol 1e-8 from the previous final
    state; the state entering each of DOWN_SWEEP_ENTRIES."""
    p = _car()
    m = p.model
    x = m.equilibrium_state(p, 130.0) + m.lateral_state(1e-4)
    entries = {}
    for v in np.arange(130.0, DOWN_SWEEP_ENTRIES[-1] - 1.0, -2.0):
        if float(v) in DOWN_SWEEP_ENTRIES:
            entries[f"{v:.1f}"] = [float(c) for c in x]
        tr = simulate(p, float(v), x, 10.01, options=IntegratorOptions(rtol=1e-6, atol=1e-8, save_dt=0.01))
        assert tr.status.ok, v
        x = tr.final_state
    return {"protocol": "DYTSI's down-sweep from 130 m/s; the state entering each speed", "entry_states": entries}


def asymmetric_70() -> dict:
    """The car's hunting carried from 100 to 70 m/s: 20 s at 100 m/s from every wheelset at 8 mm,
    a 30 s ramp at -1 m/s^2, 20 s at 70 m/s (default integrator options)."""
    p = _car()
    names = list(p.model.state_names)
    x = np.zeros(p.model.dim)
    for k in (1, 2, 3, 4):
        x[names.index(f"ws{k}.y")] = 0.008
    x = steady_state(p, 100.0, x, 20.0).final_state
    ss = steady_state(p, 100.0, x, 30.0, speed_rate=-1.0)
    assert ss.status.ok
    ss = steady_state(p, 70.0, ss.final_state, 20.0, tail_fraction=0.5)
    assert ss.status.ok
    return {"protocol": "20 s at 100 m/s from ws1..ws4.y = 8 mm, ramp -1 m/s^2 to 70 m/s, 20 s at 70 m/s",
            "speed_ms": 70.0, "state": [float(c) for c in ss.final_state]}


def pitchfork() -> dict:
    """The symmetric cycles of the branch followed down from the cycle carried to 77.5 m/s by a
    ramp from 100 m/s (full-period equations, the car's continuation defaults with max_angle_rad
    0.6): every cycle (speed, period, state on the Poincaré section) down to 76.85 m/s."""
    p = _car()
    opts = ContinuationOptions(**{**CONTINUATION_DEFAULTS, "max_angle_rad": 0.6})
    pr = cycle_problem(p, "V")
    first, why = _cycle_from_ramp(pr, 100.0, 77.5, 1.0, opts)
    assert first is not None, why
    d = pr.dim
    br = continue_cycles(pr, vmin=76.85, vmax=77.6, start="cycle", start_value=first.lam(), x0=first.z[:d],
                         period=first.period(), options=opts)
    assert br.status.ok, br.message
    return {"protocol": "symmetric cycles from the ramp 100 -> 77.5 m/s, continued down to 76.85 m/s",
            "branch_points_ms": [float(b.value) for b in br.branch_points],
            "cycles": [{"speed_ms": float(v), "period_s": float(T), "state": [float(c) for c in x]}
                       for v, T, x in zip(br.values, br.period_s, br.x0)]}


SECTIONS = {"down_sweep": down_sweep, "asymmetric_70": asymmetric_70, "pitchfork": pitchfork}


def main(names):
    for name in names or SECTIONS:
        entry = SECTIONS[name]()
        entry["recorded"] = f"railhopf {railhopf.__version__}, {datetime.date.today().isoformat()}"
        # read just before writing: sections may be recorded by processes running side by side
        data = json.loads(OUT.read_text()) if OUT.exists() else {}
        data["model"] = "cooperrider-car, preset dytsi"
        data["state_names"] = list(_car().model.state_names)
        data[name] = entry
        OUT.parent.mkdir(exist_ok=True)
        OUT.write_text(json.dumps(data, indent=1) + "\n")
        print(f"{name}: written to {OUT}")


if __name__ == "__main__":
    main(sys.argv[1:])
