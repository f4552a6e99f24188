"""docs/questions.md: every command in its console blocks runs as written (exit 0), from a folder
holding the files the page shows, and prints the numbers the page quotes."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest
from typer.testing import CliRunner

from railhopf.cli import app

DOC = Path(__file__).resolve().parents[1] / "docs" / "questions.md"
TEXT = DOC.read_text(encoding="utf-8")
COMMANDS = [line for block in re.findall(r"```console\n(.*?)```", TEXT, flags=re.S)
            for line in block.splitlines() if line.strip()]
FILES = dict(re.findall(r"<!-- file: (\S+) -->\n```\w*\n(.*?)```", TEXT, flags=re.S))


def test_the_page_has_one_command_per_question_and_its_files():
    assert len(COMMANDS) >= 6 and all(c.startswith("railhopf ") for c in COMMANDS)
    assert set(FILES) == {"tolerances.toml", "my_car.toml"}


@pytest.mark.parametrize("command", COMMANDS)
def test_command_runs_as_written(command, tmp_path, monkeypatch):
    for name, text in FILES.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    args = shlex.split(command)[1:]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.output
    # the numbers the page quotes, from the same command's JSON
    quoted = {"--model cooperrider-car": {"critical_speed_kmh": (392.42, 0.005)},
              "--nonlinear": {"linear_critical_speed_kmh": (160.0, 0.005),
                              "nonlinear_critical_speed_kmh": (156.531, 0.001)},
              "my_car.toml": {"critical_speed_ms": (50.93, 0.005)}}
    for key, numbers in quoted.items():
        if key in command:
            d = json.loads(CliRunner().invoke(app, [*args, "--json"]).stdout)
            for name, (value, tol) in numbers.items():
                assert d[name] == pytest.approx(value, abs=tol), name
