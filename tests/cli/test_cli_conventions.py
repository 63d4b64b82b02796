"""Every user mistake of issue 20 driven through the real `calfarm` (a subprocess): the exit code,
the one-line message, and no traceback; plus the conventions every subcommand shares."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from calfarm_kin._version import __version__
from calfarm_kin.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]


def _env() -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    return dict(env, PYTHONPATH=str(ROOT), MUJOCO_GL="egl")


def calfarm(*args, cwd, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "calfarm_kin.cli", *map(str, args)],
        cwd=cwd,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def assert_one_line_error(res, *fragments, code=2):
    assert res.returncode == code, (res.returncode, res.stdout, res.stderr)
    assert "Traceback" not in res.stderr + res.stdout, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ": error: " in ln]
    assert len(errors) == 1, res.stderr
    for f in fragments:
        assert f in errors[0], (f, errors[0])
    return errors[0]


@pytest.fixture
def work(tmp_path):
    (tmp_path / "afile").write_text("not a folder\n")
    return tmp_path


# (arguments, fragments of the one error line); each must also be refused BEFORE the work starts,
# i.e. before the command prints its "calfarm <command>: <what it runs>" start line
BAD_CASES = [
    (
        ["simulate", "--scenario", "handover", "--json", "/proc/calfarm-missing/x.json"],
        ["--json /proc/calfarm-missing/x.json", "cannot create the folder"],
    ),
    (["workspace", "--out", "afile"], ["--out afile is a file, not a folder"]),
    (["workspace", "--out", "afile", "--collision-free"], ["is a file, not a folder"]),
    (["bench", "ik", "--out", "afile", "--no-peers"], ["calfarm bench ik:", "is a file"]),
    (["simulate", "--json", "afile/x.json"], ["afile is a file, not a folder"]),
    (["simulate", "--json", "."], ["must name a .json file"]),
    (["simulate", "--video", "/proc/calfarm-missing/v.mp4"], ["--video", "cannot create"]),
    (["simulate", "--video", "clip.avi"], ["--video must name a .mp4 file"]),
    (["sim", "export", "afile/m.xml"], ["afile is a file, not a folder"]),
    (["export", "--out", "afile"], ["is a file, not a folder"]),
    (["info", "--json", "afile/i.json"], ["afile is a file"]),
    (
        ["simulate", "--scenario", "stand", "--seed", "3"],
        ["--seed does not apply to --scenario stand", "takes --duration"],
    ),
    (
        ["simulate", "--scenario", "stand", "--depth-noise", "0.01"],
        ["--depth-noise does not apply", "takes --duration"],
    ),
    (
        ["simulate", "--scenario", "grasp", "--duration", "2"],
        ["--duration does not apply to --scenario grasp", "takes --seed, --depth-noise"],
    ),
    (
        ["simulate", "--scenario", "reach", "--seed", "1", "--depth-noise", "0.1"],
        ["--seed, --depth-noise do not apply"],
    ),
    (["simulate", "--duration", "-1"], ["--duration must be > 0"]),
    (["simulate", "--viewer"], ["--viewer needs a display", "--video"]),
    (["workspace", "--samples", "1.5"], ["--samples must be a positive integer", "'1.5'"]),
    (["workspace", "--samples", "0"], ["--samples must be a positive integer"]),
    (["workspace", "--samples", "lots"], ["--samples must be a positive integer"]),
    (
        ["workspace", "--method", "grid", "--seed", "4"],
        ["--seed does not apply to --method grid", "takes --samples"],
    ),
    (["bench", "ik", "--reachable", "0"], ["--reachable", "at least 1"]),
    (["view", "--side", "left"], ["--side only applies together with --target"]),
    (["view", "--samples", "100"], ["--samples only applies together with --workspace"]),
    (["wholebody"], ["no target"]),
    (["wholebody", "--pose", "lift", "--left", "0.3", "0", "0.1"], ["either --pose or"]),
    (["simulate", "--scenario", "fly"], ["invalid choice: 'fly'"]),
    (
        ["simulate", "--scenario", "stand", "--vx", "0"],  # given, even at its default
        ["--vx does not apply to --scenario stand"],
    ),
    (
        ["simulate", "--scenario", "walk", "--viewer"],
        ["--viewer does not apply to --scenario walk", "--vx"],
    ),
    (["simulate", "--scenario", "walk", "--depth-noise", "0.01"], ["--depth-noise does not"]),
    (["simulate", "--scenario", "walk", "--vx", "nan", "--duration", "1"], ["vx"]),
    (["nosuchcommand"], ["invalid choice"]),
    (
        ["run", "lift the box with both arms", "--model", "m"],
        ["--model does not apply to --planner rule", "takes --seed"],
    ),
    (["run", "lift the box with both arms", "--json", "afile/run.json"], ["afile is a file"]),
    (["run", "lift the box with both arms", "--trace-figure", "t.jpg"], ["must name a .png"]),
    (["run", "lift the box with both arms", "--max-queries", "2.5"], ["--max-queries must be"]),
]


@pytest.mark.parametrize("args, fragments", BAD_CASES, ids=[" ".join(a) for a, _ in BAD_CASES])
def test_bad_case_is_one_line_before_the_work(work, args, fragments):
    res = calfarm(*args, cwd=work)
    assert_one_line_error(res, *fragments)
    assert not any(
        ln.startswith(("calfarm simulate: ", "calfarm workspace: ")) and ": error: " not in ln
        for ln in res.stderr.splitlines()
    ), res.stderr
    if "afile" in " ".join(args):
        assert (work / "afile").read_text() == "not a folder\n"


def test_missing_folders_are_created_by_every_command(work):
    res = calfarm("simulate", "--duration", "0.2", "--json", "a/b/stand.json", cwd=work)
    assert res.returncode == 0, res.stderr
    assert json.loads((work / "a/b/stand.json").read_text())["scenario"] == "stand"
    res = calfarm("sim", "export", "c/d/go2.xml", cwd=work)
    assert res.returncode == 0 and (work / "c/d/go2.xml").is_file(), res.stderr
    res = calfarm("workspace", "--samples", "1e3", "--out", "e/f", "--json", "g/ws.json", cwd=work)
    assert res.returncode == 0, res.stderr
    assert (work / "e/f/workspace.json").is_file()
    data = json.loads((work / "g/ws.json").read_text())
    assert data["samples_per_side"] == {"left": 1000, "right": 1000}  # 1e3 read as a count
    assert data["interrupted"] is False


def test_grid_rounding_is_announced(work):
    res = calfarm("workspace", "--method", "grid", "--samples", "100", "--out", "ws", cwd=work)
    assert res.returncode == 0, res.stderr
    assert "5x5x5 grid: 125 samples per arm" in res.stderr
    assert json.loads((work / "ws/workspace.json").read_text())["samples_per_side"]["left"] == 125


def test_closed_output_pipe_is_quiet(work):
    proc = subprocess.Popen(
        [sys.executable, "-m", "calfarm_kin.cli", "info", "--params"],
        cwd=work,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    proc.stdout.close()  # the reader is gone before anything is written
    err = proc.stderr.read()
    assert proc.wait(timeout=120) == 141
    assert err == "", err
    shell = subprocess.run(
        [
            "bash",
            "-c",
            f"{sys.executable} -m calfarm_kin.cli info --params | head -3; exit ${{PIPESTATUS[0]}}",
        ],
        cwd=work,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert shell.returncode in (0, 141) and "Traceback" not in shell.stderr, shell.stderr
    assert len(shell.stdout.splitlines()) == 3


def test_bare_calfarm_prints_its_help_and_version(work):
    res = calfarm(cwd=work)
    assert res.returncode == 0 and "usage: calfarm" in res.stdout and "simulate" in res.stdout
    res = calfarm("sim", cwd=work)
    assert res.returncode == 0 and "export" in res.stdout
    res = calfarm("--version", cwd=work)
    assert res.returncode == 0 and res.stdout.strip() == f"calfarm {__version__}"


def test_json_to_stdout_holds_only_json(work):
    res = calfarm("info", "--json", cwd=work)
    assert res.returncode == 0 and json.loads(res.stdout)["nq"] == 27
    res = calfarm("info", "--json", "-", cwd=work)
    assert json.loads(res.stdout)["nq"] == 27
    res = calfarm("simulate", "--duration", "0.2", "--json", cwd=work)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["scenario"] == "stand"
    assert "realtime_factor:" in res.stderr  # the text summary moved to stderr
    res = calfarm("info", "--json", "info.json", cwd=work)
    assert json.loads((work / "info.json").read_text())["nq"] == 27 and "nq" in res.stdout


def _leaf_parsers(parser, prefix=("calfarm",)):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _leaf_parsers(sub, (*prefix, name))
    yield prefix, parser


def test_every_option_shows_its_default_and_json_is_one_convention():
    leaves = dict(_leaf_parsers(build_parser()))
    for name, parser in leaves.items():
        help_text = parser.format_help()
        for action in parser._actions:
            if (
                action.default not in (None, False, argparse.SUPPRESS)
                and action.option_strings
                and action.help is not argparse.SUPPRESS
                and not isinstance(action, (argparse._HelpAction, argparse._VersionAction))
            ):
                assert "default" in parser._get_formatter()._format_action(action), (name, action)
            if action.dest == "json":
                assert action.nargs == "?" and action.const == "-", name
        assert "(default: None)" not in help_text and "(default: False)" not in help_text
    with_json = {
        " ".join(n) for n, p in leaves.items() if any(a.dest == "json" for a in p._actions)
    }
    assert {
        "calfarm info",
        "calfarm workspace",
        "calfarm simulate",
        "calfarm wholebody",
        "calfarm export",
        "calfarm sim export",
        "calfarm bench ik",
        "calfarm run",
    } <= with_json


def test_help_texts_match_the_code():
    from calfarm_kin.cli import wholebody, workspace
    from calfarm_kin.kinematics import VOXEL_SIZE_M
    from calfarm_kin.wholebody import WholeBodyConfig

    assert workspace.DEFAULT_VOXEL_M == VOXEL_SIZE_M
    assert wholebody.DEFAULT_MARGIN_M == WholeBodyConfig().com_margin_m
    view = dict(_leaf_parsers(build_parser()))[("calfarm", "view")].format_help()
    assert "reach-mode IK" in view and "track-mode" not in view
