"""Time the contact-geometry pre-processor: 401 lateral displacements of S1002 on 60E1 1:40.

Run: ``python benchmarks/bench_contact_geometry.py`` (add ``--repeat N``). The first call compiles
or loads the numba kernels from their cache; the timed calls are after that warm-up. Target:
<= 0.2 s per 401 displacements (docs/profiles.md).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from railhopf.wheelrail.geometry import GeometryOptions, Track, Wheelset, _pack, _search, contact_geometry
from railhopf.wheelrail.profiles import rail_60e1, s1002


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timed repetitions (the best is reported)")
    parser.add_argument("--points", type=int, default=401, help="number of lateral displacements")
    args = parser.parse_args()
    ws = Wheelset(s1002())
    tr = Track(rail_60e1(0.0), inclination=1 / 40)
    ys = np.linspace(-0.010, 0.010, args.points)
    t0 = time.perf_counter()
    contact_geometry(ws, tr, ys)
    warm = time.perf_counter() - t0
    full, kernel = [], []
    opts = GeometryOptions()
    packed = _pack(ws, tr, opts)
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        g = contact_geometry(ws, tr, ys)
        full.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        _search(packed, ys, opts)
        kernel.append(time.perf_counter() - t0)
    print(f"contact geometry, {args.points} displacements, S1002 on 60E1 1:40")
    print(f"  first call (compile or cache load): {warm:.3f} s")
    print(f"  contact_geometry (best of {args.repeat}): {min(full):.4f} s   (target <= 0.2 s)")
    print(f"  of which the compiled search:      {min(kernel):.4f} s")
    print(f"  jumps bracketed: {len(g.jumps)}; all converged: {g.ok}")


if __name__ == "__main__":
    main()
