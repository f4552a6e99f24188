"""The first-compilation notice: a dispatcher needs compiling when it has no signature in this
process and no valid entry in numba's on-disk cache; the notice is given once per engine."""

from __future__ import annotations

import subprocess
import sys
import textwrap

from railhopf.compiled import engines

KERNEL = textwrap.dedent("""
    from numba import njit

    @njit(cache=True)
    def twice(x):
        return 2.0 * x
""")


def test_needs_compile_follows_the_process_and_the_disk_cache(tmp_path, monkeypatch):
    (tmp_path / "notice_kernel.py").write_text(KERNEL)
    monkeypatch.syspath_prepend(str(tmp_path))
    import notice_kernel

    assert engines.needs_compile(notice_kernel.twice)       # nothing compiled, nothing on disk
    assert notice_kernel.twice(1.5) == 3.0
    assert not engines.needs_compile(notice_kernel.twice)   # compiled here (and saved)
    probe = ("import sys; sys.path.insert(0, sys.argv[1]); import notice_kernel; from railhopf.compiled import engines; "
             "print(engines.needs_compile(notice_kernel.twice))")
    r = subprocess.run([sys.executable, "-c", probe, str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert r.stdout.strip() == "False", r.stderr[-500:]      # another process loads it from disk


def test_notice_is_given_once_per_engine_and_only_before_a_compile(monkeypatch):
    class Fresh:          # a dispatcher with no signature and no cache: will compile
        signatures = ()

    class Compiled:
        signatures = ("float64(float64)",)

    said = []
    monkeypatch.setattr(engines, "compile_notice", said.append)
    monkeypatch.setattr(engines, "_NOTIFIED", set())
    engines._notice_compile("generic", "the shared engine", (Compiled(),))
    assert said == []
    engines._notice_compile("generic", "the shared engine", (Compiled(), Fresh()))
    engines._notice_compile("generic", "the shared engine", (Fresh(),))
    assert len(said) == 1 and "compiling the shared engine (once per machine" in said[0]
