"""The resumable store: one JSON line per finished point, crash-tolerant reading, manifests."""

from __future__ import annotations

import json

import pytest

from railhopf.errors import ConfigError
from railhopf.execution.store import POINTS_FILE, ResultStore, point_key, read_records


def _rec(key, **kw):
    return {"key": key, "max_abs_lateral_m": 1e-2, "x_final": [0.1 + 1e-17, 1 / 3, -2.0, 7e-300], **kw}


def test_records_round_trip_exactly(tmp_path):
    # the final state must come back bit for bit, or a resumed chain would differ from an
    # uninterrupted one
    k = point_key("Kx", 0.9e6, "up", 160 / 3.6)
    with ResultStore(tmp_path, {"a": 1}) as st:
        st.append(_rec(k))
    back = read_records(tmp_path / POINTS_FILE)[k]
    assert back["x_final"] == [0.1 + 1e-17, 1 / 3, -2.0, 7e-300]
    assert point_key("Kx", float(repr(0.9e6)), "up", float(repr(160 / 3.6))) == k


def test_cut_last_line_is_ignored_and_repaired(tmp_path):
    # a kill -9 in the middle of a write leaves a line without newline: that point is lost,
    # the others are kept, and the next append starts on a fresh line
    with ResultStore(tmp_path, {"a": 1}) as st:
        st.append(_rec("p1"))
        st.append(_rec("p2"))
    path = tmp_path / POINTS_FILE
    path.write_bytes(path.read_bytes() + b'{"key": "p3", "max_abs')
    assert set(read_records(path)) == {"p1", "p2"}
    with ResultStore(tmp_path, {"a": 1}, resume=True) as st:
        assert set(st.records) == {"p1", "p2"}
        st.append(_rec("p3"))
    lines = path.read_bytes().splitlines()
    assert [json.loads(x)["key"] for x in lines] == ["p1", "p2", "p3"]


def test_resume_refuses_a_different_study(tmp_path):
    with ResultStore(tmp_path, {"values": [1.0, 2.0], "speeds_ms": [40.0]}) as st:
        st.append(_rec("p1"))
    with pytest.raises(ConfigError, match="values"):
        ResultStore(tmp_path, {"values": [1.0, 3.0], "speeds_ms": [40.0]}, resume=True)


def test_existing_points_need_resume_or_overwrite(tmp_path):
    with ResultStore(tmp_path, {"a": 1}) as st:
        st.append(_rec("p1"))
    with pytest.raises(ConfigError, match="--resume"):
        ResultStore(tmp_path, {"a": 1})
    with ResultStore(tmp_path, {"a": 1}, overwrite=True) as st:
        assert st.records == {}
    assert read_records(tmp_path / POINTS_FILE) == {}


def test_record_without_key_is_rejected(tmp_path):
    with ResultStore(tmp_path, {"a": 1}) as st, pytest.raises(ValueError):
        st.append({"max_abs_lateral_m": 1.0})
