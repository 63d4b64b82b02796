"""`--realism` on the command line: `calfarm simulate` and `calfarm run` offer it, refuse a bad
level (or a scenario it does not apply to) with one clear error, and the level chosen is the one
the run used and recorded (walk: `details.realism`; tasks: `realism`)."""

from __future__ import annotations

import json

import pytest

from calfarm_kin.cli import main
from calfarm_kin.state import REALISM_LEVELS


def _error(capsys) -> str:
    """The one error line on stderr (argparse's, or the CLI's own)."""
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    lines = [ln for ln in err.splitlines() if "error:" in ln]
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.parametrize("command", [["simulate"], ["run", "pick up the object"]])
def test_help_offers_the_three_levels(capsys, command):
    assert main([command[0], "--help"]) == 0
    out = capsys.readouterr().out
    assert "--realism" in out
    assert all(level in out for level in REALISM_LEVELS)


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--scenario", "walk", "--realism", "bogus"],
        ["simulate", "--scenario", "grasp", "--realism", "Nominal"],
        ["run", "pick up the object from the ground", "--realism", "bogus"],
    ],
)
def test_a_bad_level_is_refused_naming_the_levels(capsys, argv):
    assert main(argv) == 2
    line = _error(capsys)
    assert "--realism" in line and repr(argv[-1]) in line, line
    assert all(level in line for level in REALISM_LEVELS), line


def test_realism_is_refused_where_it_does_not_apply(capsys):
    assert main(["simulate", "--scenario", "stand", "--realism", "harsh"]) == 2
    line = _error(capsys)
    assert "--realism does not apply to --scenario stand" in line, line


def _simulate(tmp_path, name: str, *argv: str) -> dict:
    out = tmp_path / f"{name}.json"
    assert main(["simulate", *argv, "--json", str(out)]) == 0
    return json.loads(out.read_text())


def test_simulate_walk_runs_and_records_the_level(tmp_path):
    walk = ["--scenario", "walk", "--vx", "0.3", "--duration", "1.5"]
    runs = {
        level: _simulate(tmp_path, level, *walk, "--realism", level) for level in ("ideal", "harsh")
    }
    default = _simulate(tmp_path, "default", *walk)
    assert default["details"]["realism"] == "nominal"
    for level, res in runs.items():
        assert res["details"]["realism"] == level
        assert not res["fell"]
    # the level was applied, not only written down: the runs differ
    assert runs["ideal"]["details"]["distance_m"] != runs["harsh"]["details"]["distance_m"]
    assert runs["ideal"]["details"]["distance_m"] != default["details"]["distance_m"]


def test_simulate_task_records_the_level_and_its_camera(tmp_path):
    res = _simulate(
        tmp_path, "grasp", "--scenario", "grasp", "--near", "--seed", "3", "--realism", "ideal"
    )
    assert res["realism"] == "ideal"
    assert res["depth_noise_m"] == 0.0  # the ideal level's camera
    assert res["success"]


def test_run_records_the_level(tmp_path):
    out = tmp_path / "run.json"
    argv = ["run", "pick up the object from the ground", "--realism", "harsh"]
    assert main([*argv, "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    assert res["realism"] == "harsh"
