"""Skills that walk to their object (issue 13): Search, Approach, Pre-align on the walker, far
placements, the legs never walking with an arm out, one far grasp end to end."""

import json
import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from calfarm_kin.cli import main  # noqa: E402
from calfarm_kin.errors import CalfarmError  # noqa: E402
from calfarm_kin.skills import (  # noqa: E402
    DONE,
    FAR_BEARING_RAD,
    FAR_DISTANCE_M,
    Placement,
    Skill,
    SkillRunner,
    TaskConfig,
    TaskScene,
    far_placement,
    random_placement,
    start_distance_m,
)
from calfarm_kin.skills.body import HOLD, Legs, base_pose, to_body, wrap_angle  # noqa: E402
from calfarm_kin.skills.phase_config import PhaseConfig  # noqa: E402
from calfarm_kin.skills.phases import Done  # noqa: E402
from calfarm_kin.skills.tasks.lift import default_config as lift_config  # noqa: E402
from calfarm_kin.skills.walking import (  # noqa: E402
    Approach,
    PreAlign,
    ReachCheck,
    Search,
    Standoff,
)
from calfarm_kin.skills.world import TaskWorld  # noqa: E402


@pytest.fixture(scope="module")
def lift_scene(robot):
    scene = TaskScene(robot, "lift", TaskConfig())
    yield scene
    scene.close()


def _run(w: TaskWorld, skill: Skill, max_s: float, *, watch=None) -> SkillRunner:
    runner = SkillRunner(skill)
    while not runner.finished and w.t < max_s:
        runner.tick(w.t)
        w.step()
        if watch is not None:
            watch(runner)
    return runner


def _world(robot, scene, placement, seed=0):
    return TaskWorld(robot, scene, placement, TaskConfig(), np.random.default_rng(seed))


def test_far_placements_follow_the_protocol(robot):
    rng = np.random.default_rng(1)
    places = [far_placement("grasp", rng) for _ in range(200)]
    d = np.array([start_distance_m(p, robot) for p in places])
    assert FAR_DISTANCE_M[0] <= d.min() and d.max() <= FAR_DISTANCE_M[1]
    bearing = np.array([math.atan2(p.y_m, p.x_m) for p in places])
    assert np.abs(bearing).max() <= FAR_BEARING_RAD
    assert bearing.min() < -0.8 and bearing.max() > 0.8  # both sides drawn
    # the table of arm-base positions used without a robot matches the model
    assert abs(start_distance_m(places[0]) - d[0]) < 1e-3
    assert random_placement("lift", np.random.default_rng(3)) == random_placement(
        "lift", np.random.default_rng(3)
    )


def test_search_turns_toward_a_marker_off_to_the_side(robot, lift_scene):
    """The box 1 m away at a 55 deg bearing is outside the 73 deg view: Search's near look sees
    nothing, then it yaws left on the walker until both handles are locked."""
    b = math.radians(55)
    w = _world(robot, lift_scene, Placement(1.0 * math.cos(b), 1.0 * math.sin(b), 0.3))
    runner = _run(w, Skill("search", [Search(w), Done(w)]), 8.0)
    assert runner.succeeded and w.locked, runner.phase_log()
    yaw = base_pose(w.sim)[1]
    assert yaw > 0.15  # turned toward the box, not away
    assert w.legs.mode != HOLD and w.legs.walked_m < 0.2  # turned in place
    c = to_body(w.sim, 0.5 * (w.est_mean(0) + w.est_mean(1)))
    assert abs(math.atan2(c[1], c[0] - 0.33)) < math.radians(36.5)  # now in the camera's view
    assert abs(wrap_angle(yaw - b)) < b


def test_approach_stops_at_the_standoff_and_prealign_reaches_the_yaw(robot, lift_scene):
    """Approach walks to within approach_done_m of its goal behind the standoff; Pre-align turns
    to the box's axis, plants all four feet and finds both handles within reach."""
    w = _world(robot, lift_scene, Placement(0.9, -0.3, 0.9))
    sm = [("left", 0), ("right", 1)]
    standoff = Standoff([0, 1], (lift_config().standoff_lift_x_m, 0.0), axis=True)
    check = ReachCheck(w, sm)
    approach, prealign = Approach(w, standoff, check), PreAlign(w, standoff, check)
    seen = {}

    def watch(runner):
        if runner.state == "Pre-align" and "approach_err" not in seen:
            seen["approach_err"] = standoff.error(w, PhaseConfig().approach_back_m)[0]
        if w.legs.mode == "stopping" and "stop_err" not in seen:
            seen["stop_err"] = standoff.error(w)
        if w.legs.mode == "stopping":  # the reference the stop lands about
            seen["ref"] = (w.legs.walker.p_des[:2].copy(), float(w.legs.walker.yaw_des))
        if w.legs.mode != HOLD:  # walking only with both arms home
            assert w.legs.arms_home()

    runner = _run(w, Skill("walk", [Search(w), approach, prealign, Done(w)]), 25.0, watch=watch)
    assert runner.succeeded, runner.phase_log()
    assert np.linalg.norm(seen["approach_err"]) < PhaseConfig().approach_done_m + 0.01
    e, ey = seen["stop_err"]  # where Pre-align stopped walking
    assert (
        np.linalg.norm(e) < PhaseConfig().prealign_tol_m
        and abs(ey) < PhaseConfig().prealign_yaw_tol_rad
    )
    # planted: the trunk was brought over the landed feet to the reference the stop aimed at
    # (frozen where the sway left it, it stood 1-6 cm off)
    xy, yaw = base_pose(w.sim)
    assert np.linalg.norm(xy - seen["ref"][0]) < 0.008
    # 9.5 mrad on the truth, 11.9 to 27 on measured state: which half gait cycle the stop
    # lands in flips with 1e-9 rad of leg-target noise (7 of 20 runs over 15 mrad, with the
    # Newton leg IK as with the closed form), and the IMU's yaw noise and drift add
    assert abs(wrap_angle(yaw - seen["ref"][1])) < 0.03
    assert abs(standoff.error(w)[1]) < PhaseConfig().prealign_yaw_tol_rad + 0.01
    assert w.legs.planted() and w.sim.feet_in_contact().all()
    assert check.residual_m < check.tol_m
    assert w.legs.walked_m > 0.5


def test_legs_refuse_to_walk_with_an_arm_extended(robot, lift_scene):
    w = _world(robot, lift_scene, Placement(0.23, 0.0, 0.0))
    legs: Legs = w.legs
    legs.walk(0.0, 0.0, 0.0)  # arms home: fine
    legs.stop()
    for _ in range(60):
        w.step()
    assert legs.mode == HOLD
    w.arm_goal["left"] = w.arm_goal["left"] + np.array([0.03, 0.0, 0.0])
    with pytest.raises(CalfarmError, match="hold pose"):
        legs.walk(0.2, 0.0, 0.0)
    legs.walk(0.0, 0.0, 0.0, arm_out=True)  # a step with an arm out, asked for explicitly
    assert legs.mode != HOLD
    legs.stop()
    for _ in range(60):
        w.step()
    legs.carrying = True  # carrying an object is the exception
    legs.walk(0.0, 0.0, 0.0)
    assert legs.mode != HOLD


@pytest.mark.slow
def test_far_grasp_end_to_end_cli(tmp_path):
    """From 0.8 m away: walk, plant, grasp and lift, all four feet planted from Extend to Done;
    the JSON carries the walking keys."""
    out = tmp_path / "grasp.json"
    assert main(["simulate", "--scenario", "grasp", "--seed", "0", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    for key in (
        "start_distance_m",
        "walked_m",
        "phase_times_s",
        "feet_planted_while_manipulating",
        "failures",
    ):
        assert key in res
    assert res["success"], res["failures"]
    assert 0.6 <= res["start_distance_m"] <= 1.5
    assert res["walked_m"] > 0.5
    assert res["feet_planted_while_manipulating"] and res["all_feet_in_contact"]
    assert [tr["to"] for tr in res["phase_log"]] == [
        "Search",
        "Approach",
        "Pre-align",
        "Extend",
        "Servo",
        "Close",
        "Lift-test",
        DONE,
    ]
    times = res["phase_times_s"]
    assert set(times) == {
        "Search",
        "Approach",
        "Pre-align",
        "Extend",
        "Servo",
        "Close",
        "Lift-test",
        DONE,
    }
    assert (
        times["Approach"] > 1.0
        and abs(sum(times.values()) - res["phase_log"][-1]["t_s"] - times[DONE]) < 0.05
    )
    assert res["object_lift_m"] >= 0.03


def test_near_json_keys_and_no_walking(robot):
    from calfarm_kin.skills import run_task

    res = run_task(robot, "grasp", seed=3, config=TaskConfig(near=True)).to_dict()
    assert res["success"] and res["walked_m"] == 0.0
    assert res["feet_planted_while_manipulating"]
    assert res["start_distance_m"] < 0.3
    assert res["phase_times_s"]["Approach"] < 0.1  # within reach: nothing to walk to


def test_reach_check_binds_the_alike_markers_by_side(robot, lift_scene):
    """The box's two handles look alike: Search starts tracker 0 on the handle seen leftmost,
    but after a turn to the other of the two equivalent yaws tracker 0 follows its handle to
    the robot's right. The lift's check binds the arms by where the markers are (in place,
    for every phase sharing the list) and finds both reachable; bound by tracker identity each
    arm would reach across to the far handle."""
    place = random_placement("lift", np.random.default_rng(3), robot, near=True)
    w = _world(robot, lift_scene, place)
    runner = _run(w, Skill("search", [Search(w), Done(w)]), 4.0)
    assert runner.succeeded and w.locked, runner.phase_log()
    assert to_body(w.sim, w.est_mean(0))[1] > to_body(w.sim, w.est_mean(1))[1]
    sm = [("left", 0), ("right", 1)]
    assert ReachCheck(w, sm, by_side=sm)() and sm == [("left", 0), ("right", 1)]
    w.trackers.reverse()  # what a half turn does to the trackers' order
    w.est.reverse()
    by_identity = ReachCheck(w, [("left", 0), ("right", 1)])
    assert not by_identity()
    by_side = ReachCheck(w, sm, by_side=sm)
    assert by_side() and sm == [("left", 1), ("right", 0)]
    assert by_identity.residual_m > 0.01 > by_side.residual_m
    pair, left = [("left", 0), ("right", 1)], [("left", 0)]  # the handover's binding
    ReachCheck(w, left, by_side=pair)()
    assert pair == sm and left == sm[:1]
