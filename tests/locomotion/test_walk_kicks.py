"""Velocity kicks on the walking trunk: applied where and when asked, refused when out of range."""

from __future__ import annotations

import math

import numpy as np
import pytest

from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.run import WalkOptions, run_walk
from calfarm_kin.locomotion.walk_loop import Kicks


def test_a_lateral_kick_is_applied_once_and_the_walker_stays_up():
    res = run_walk(options=WalkOptions(vx=0.3, duration_s=3.0, kick_m_s=(0.0, 1.0), kick_at_s=1.5))
    kicks = res.details["kicks"]
    assert kicks["count"] == 1 and kicks["largest_m_s"] == pytest.approx(1.0)
    assert kicks["first_at_s"] == pytest.approx(1.5)
    assert not res.fell
    assert res.achieved["vy"] > 0.05  # the kick moved it sideways (unkicked: |vy| < 0.005)
    assert res.top_speed_m_s > 0.4


def test_no_kick_by_default():
    kicks = run_walk(options=WalkOptions(vx=0.3, duration_s=1.0)).details["kicks"]
    assert kicks["count"] == 0 and kicks["first_at_s"] is None


def test_the_kick_falls_on_its_physics_step_in_the_heading_frame():
    from calfarm_kin.locomotion.legs import nominal_stance
    from calfarm_kin.locomotion.walk_world import load_walking_robot, walking_simulator

    k = Kicks((0.0, 1.0), 0.51, None, np.random.default_rng(0))
    assert k.step_of(0.48, 0.004, 5) is None  # the tick from 0.48 s ends at 0.50 s
    assert k.step_of(0.50, 0.004, 5) == 2  # 0.51 s is in the third 4 ms step from 0.50 s
    assert k.step_of(0.51 + 1e-12, 0.004, 5) == 0  # a clock a hair past the time: now
    robot = load_walking_robot("calfarm")
    sim = walking_simulator(robot)
    q = nominal_stance(robot)
    q[3:7] = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))  # xyzw: yawed 90 deg
    sim.reset(q)
    v0 = sim.data.qvel.copy()
    k.apply(sim)  # lateral (the trunk's left) is world -x when it faces +y
    dv = sim.data.qvel - v0
    assert dv[0:3] == pytest.approx([-1.0, 0.0, 0.0], abs=1e-12)
    assert not np.any(dv[3:])
    assert k.count == 1 and k.next_s == math.inf


def test_random_kicks_come_every_period_within_the_bounds_from_their_own_stream():
    opt = WalkOptions(vx=0.2, duration_s=4.0, kick_m_s=(0.3, 0.4), kick_at_s=1.0, kick_every_s=1.0)
    res = run_walk(options=opt)
    kicks = res.details["kicks"]
    assert kicks["count"] == 3  # at 1, 2 and 3 s of a 4 s walk
    assert 0 < kicks["largest_m_s"] <= 0.5
    assert not res.fell
    again = run_walk(options=opt)
    assert again.details["kicks"] == kicks and again.achieved == res.achieved


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("kick_m_s", (6.0, 0.0), r"kick_m_s must be finite with \|dv\| <= 5 m/s"),
        ("kick_m_s", (4.0, 4.0), r"\|dv\| <= 5 m/s"),
        ("kick_m_s", (math.nan, 0.0), "kick_m_s must be finite"),
        ("kick_m_s", (1.0,), r"kick_m_s must be \(forward, lateral\)"),
        ("kick_m_s", ("1", 0.0), r"kick_m_s must be a number \[m/s\]"),
        ("kick_at_s", -1.0, r"kick_at_s must be within \[0, 3600\] s"),
        ("kick_at_s", math.inf, r"kick_at_s must be within \[0, 3600\] s"),
        ("kick_every_s", 0.0, r"kick_every_s must be None or within \[0.1, 3600\] s"),
        ("kick_every_s", math.nan, r"kick_every_s must be None or within"),
    ],
)
def test_bad_kicks_raise_calfarm_error_naming_the_field_and_range(field, value, match):
    kw = {"kick_m_s": (0.5, 0.0), field: value}
    with pytest.raises(CalfarmError, match=match):
        run_walk(options=WalkOptions(duration_s=1.0, **kw))


def test_random_kicks_need_a_size():
    with pytest.raises(CalfarmError, match="kick_every_s needs a kick_m_s"):
        run_walk(options=WalkOptions(duration_s=1.0, kick_every_s=2.0))


def test_cli_kick_flags(tmp_path):
    import json

    from calfarm_kin.cli import main

    out = tmp_path / "walk.json"
    args = ["simulate", "--scenario", "walk", "--vx", "0.3", "--duration", "2"]
    assert main([*args, "--kick", "0", "0.5", "--kick-at", "1.2", "--json", str(out)]) == 0
    kicks = json.loads(out.read_text())["details"]["kicks"]
    assert kicks["count"] == 1 and kicks["kick_m_s"] == [0.0, 0.5] and kicks["kick_at_s"] == 1.2
    assert main([*args, "--kick", "9", "0"]) == 2
    assert main([*args, "--kick", "1", "0", "--kick-every", "0.01"]) == 2
    assert main(["simulate", "--scenario", "stand", "--kick", "1", "0"]) == 2
