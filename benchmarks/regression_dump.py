"""Bit-for-bit regression check of the integrator between two source trees.

Runs a fixed set of survey2012 simulations (four starts and speeds, each as a stored run and as a
steady-state run) and either writes everything they return to a file or compares it with such a
file: time samples, states, step/RHS/switch counts, every crossing, extrema and Poincaré points.
A change that claims "the same steps and results" must report 0 differences.

    PYTHONPATH=/path/to/old/tree/src python benchmarks/regression_dump.py --write old.pkl
    python benchmarks/regression_dump.py --compare old.pkl

(the first line runs the old tree's railhopf; the second the installed one).
"""

from __future__ import annotations

import argparse
import pickle
import warnings

import numpy as np

import railhopf as rh
from railhopf.simulation import simulate, steady_state

CASES = ((170 / 3.6, 0.02, 20.0), (200 / 3.6, 0.02, 10.0), (140 / 3.6, 0.001, 30.0), (156 / 3.6, 0.015, 10.0))


def results() -> dict:
    p = rh.load_preset("survey2012")
    out = {}
    for V, y0, T in CASES:
        tr = simulate(p, V, (y0, 0, 0, 0), T)
        out[(V, y0, "simulate")] = (tr.states, tr.t_s, tuple(tr.stats.to_dict().values()),
                                    [(c.t_s, c.surface, c.direction) for c in tr.crossings], tr.lateral_extrema_m,
                                    tr.yaw_extrema_rad, tr.poincare_states)
        ss = steady_state(p, V, (y0, 0, 0, 0), T)
        out[(V, y0, "steady")] = (ss.lateral_max_m, ss.lateral_min_m, ss.yaw_max_rad, ss.yaw_min_rad, ss.final_state,
                                  tuple(ss.stats.to_dict().values()))
    return out


def compare(a: dict, b: dict) -> int:
    bad = 0
    for k in a:
        for i, (x, y) in enumerate(zip(a[k], b[k])):
            same = (np.shape(x) == np.shape(y) and np.array_equal(x, y)) if isinstance(x, np.ndarray) else x == y
            if not same:
                print(f"difference: {k} field {i}")
                bad += 1
    return bad


def main():
    ap = argparse.ArgumentParser()
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", help="write the results of this tree to a file")
    g.add_argument("--compare", help="compare this tree's results with a file written by --write")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    res = results()
    if args.write:
        with open(args.write, "wb") as f:
            pickle.dump(res, f)
        print(f"wrote {len(res)} runs to {args.write}")
        return
    with open(args.compare, "rb") as f:
        ref = pickle.load(f)
    bad = compare(ref, res)
    print(f"compared {len(ref)} runs ({len(CASES)} starts x stored/steady): {bad} differences")
    raise SystemExit(1 if bad else 0)


if __name__ == "__main__":
    main()
