"""Runners: local process pool and Dask give the results of a serial run; kill -9 + --resume."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from railhopf.execution.store import POINTS_FILE, read_records
from railhopf.studies import parameter_study
from railhopf.sweep import SweepOptions

from helpers import survey

KMH = 1 / 3.6
# tiny: short cap so that each point costs little; the runners must reproduce the serial
# numbers exactly whatever the cap
TINY = SweepOptions(max_time_s=6.0)
SPEEDS = np.array([150.0, 170.0, 200.0]) * KMH
VALUES = [0.8e6, 1.0e6]


def _numbers(study):
    return [(r["parameter"], r["value"], r["direction"], r["speed_ms"], r["max_abs_lateral_m"], r["frequency_hz"],
             r["converged"], r["status"]) for r in study.rows()]


@pytest.fixture(scope="module")
def serial_study():
    return parameter_study(survey(), "Kx", VALUES, SPEEDS, options=TINY, scheduler="serial")


@pytest.mark.parametrize("scheduler", ["threads", "processes"])
def test_local_pools_match_serial(serial_study, scheduler):
    pooled = parameter_study(survey(), "Kx", VALUES, SPEEDS, options=TINY, scheduler=scheduler, workers=2)
    assert pooled.stats["runner"] == scheduler and pooled.stats["workers"] == 2
    # same point function, same inputs, deterministic integrator: bitwise equal
    assert _numbers(pooled) == _numbers(serial_study)


def test_dask_local_cluster_matches_serial(serial_study):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        res = parameter_study(survey(), "Kx", VALUES, SPEEDS, options=TINY, scheduler=client)
    assert res.stats["runner"] == "dask"
    assert _numbers(res) == _numbers(serial_study)


def _cli(*args):
    return [sys.executable, "-m", "railhopf", *args]


def _study_args(out):
    return ["study", "Kx", "--values", "0.7e6,0.9e6,1.1e6", "--speeds", "140:200:3", "--unit", "kmh",
            "--max-time", "20", "--out", str(out), "--workers", "2", "--no-progress"]


def _table(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow
def test_kill9_then_resume_equals_uninterrupted(tmp_path):
    ref = tmp_path / "ref"
    subprocess.run(_cli(*_study_args(ref)), check=True, capture_output=True, timeout=300)
    total = len(read_records(ref / POINTS_FILE))
    assert total == 3 * 21 * 2

    out = tmp_path / "killed"
    proc = subprocess.Popen(_cli(*_study_args(out)), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            if len(read_records(out / POINTS_FILE)) >= 10:
                break
            if proc.poll() is not None:
                break
            time.sleep(0.01)
        # kill -9 the whole study (main process and its workers): no cleanup handler runs
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    partial = len(read_records(out / POINTS_FILE))
    assert 0 < partial < total, f"the kill should land mid-study ({partial} of {total} points on disk)"
    assert not (out / "table.csv").exists()  # the final outputs are written only at the end

    subprocess.run(_cli(*_study_args(out), "--resume"), check=True, capture_output=True, timeout=300)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stats"]["n_resumed"] >= partial  # finished points were not recomputed
    assert _table(out / "table.csv") == _table(ref / "table.csv")
    assert _table(out / "points.csv") == _table(ref / "points.csv")
    # without --resume the folder is protected
    r = subprocess.run(_cli(*_study_args(out)), capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--resume" in r.stderr


def test_interrupted_study_resumes_to_the_same_table(tmp_path, serial_study):
    # Ctrl-C after 3 points (KeyboardInterrupt from the progress callback), then resume: the
    # finished points are taken from disk, the rest computed, and the table is the same
    seen = []

    def stop_after_3(done, total):
        seen.append((done, total))
        if done >= 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        parameter_study(survey(), "Kx", VALUES, SPEEDS, options=TINY, scheduler="serial", out=tmp_path,
                        progress=stop_after_3)
    assert len(read_records(tmp_path / POINTS_FILE)) == 3
    progress = []
    res = parameter_study(survey(), "Kx", VALUES, SPEEDS, options=TINY, scheduler="serial", out=tmp_path,
                          resume=True, progress=lambda d, t: progress.append((d, t)))
    total = len(VALUES) * len(SPEEDS) * 2
    assert res.stats["n_resumed"] == 3
    assert progress[0] == (3, total) and progress[-1] == (total, total)
    assert [d for d, _ in progress] == sorted(d for d, _ in progress)
    assert _numbers(res) == _numbers(serial_study)
    assert res.table() == serial_study.table()
