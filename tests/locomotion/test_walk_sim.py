"""Short MuJoCo walks with the model-based controller, and the walk CLI's JSON."""

import json

import numpy as np
import pytest

from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.run import WalkOptions, load_commands, run_walk

KEYS = {
    "fell",
    "commanded",
    "achieved",
    "velocity_error",
    "min_base_height_m",
    "min_knee_margin_deg",
    "foot_clearance_m",
    "cost_of_transport",
    "payload_held",
    "realtime_factor",
}


def test_forward_walk_moves_forward_without_falling():
    res = run_walk(options=WalkOptions(vx=0.3, duration_s=3.0))
    d = res.to_dict()
    assert KEYS <= set(d)
    assert not res.fell
    assert res.details["distance_m"] > 0.4  # 2 s measured at 0.3 m/s = 0.6 m
    assert abs(res.achieved["vx"] - 0.3) < 0.06
    assert abs(res.achieved["vy"]) < 0.05
    assert res.min_base_height_m > 0.28
    assert res.foot_clearance_m > 0.04
    assert 0 < res.min_knee_margin_deg < 90
    json.dumps(d)


def test_yaw_in_place_turns():
    res = run_walk(options=WalkOptions(wz=0.5, duration_s=3.0))
    assert not res.fell
    assert res.achieved["wz"] == pytest.approx(0.5, abs=0.1)
    assert abs(res.achieved["vx"]) < 0.05


def test_a_fall_ends_the_run_with_fell_true():
    res = run_walk(
        options=WalkOptions(vx=0.3, duration_s=4.0, friction=0.05, push_n=200, push_at_s=1.0)
    )
    assert res.fell and res.fall_time_s is not None and res.fall_time_s < 4.0
    assert res.to_dict()["fell"] is True


def test_commands_beyond_limits_are_clipped_and_reported():
    res = run_walk(options=WalkOptions(vx=3.0, duration_s=1.0, measure_after_s=0.5))
    assert res.clipped_commands and "vx" in res.clipped_commands[0]


def test_bad_inputs_raise_calfarm_error(tmp_path):
    with pytest.raises(CalfarmError, match="vx"):
        run_walk(options=WalkOptions(vx=float("nan"), duration_s=1.0))
    with pytest.raises(CalfarmError, match="robot"):
        run_walk(options=WalkOptions(robot="spot"))
    with pytest.raises(CalfarmError, match="friction"):
        run_walk(options=WalkOptions(friction=-1.0, duration_s=1.0))
    bad = tmp_path / "c.json"
    bad.write_text(json.dumps([{"t_s": 1.0, "vx": 0.1}, {"t_s": 0.5, "vx": 0.2}]))
    with pytest.raises(CalfarmError, match="non-decreasing"):
        load_commands(bad)


def test_cli_walk_writes_the_issue_json(tmp_path):
    from calfarm_kin.cli import main

    cmds = tmp_path / "cmds.json"
    cmds.write_text(
        json.dumps(
            [{"t_s": 0, "vx": 0.2, "vy": 0, "wz": 0}, {"t_s": 1.0, "vx": 0.0, "vy": 0.1, "wz": 0}]
        )
    )
    out = tmp_path / "walk.json"
    assert (
        main(
            [
                "simulate",
                "--scenario",
                "walk",
                "--commands",
                str(cmds),
                "--duration",
                "2",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    d = json.loads(out.read_text())
    assert KEYS <= set(d) and d["fell"] is False
    assert main(["simulate", "--scenario", "walk", "--vx", "nan", "--duration", "1"]) == 2


@pytest.mark.slow
def test_stock_and_payload_walks():
    stock = run_walk(options=WalkOptions(robot="stock", vx=0.3, duration_s=4.0))
    assert not stock.fell and stock.achieved["vx"] == pytest.approx(0.3, abs=0.06)
    carry = run_walk(options=WalkOptions(vx=0.2, duration_s=4.0, payload_kg=0.5, friction=0.4))
    assert not carry.fell and carry.payload_held is not None
    assert np.isfinite(carry.cost_of_transport)
