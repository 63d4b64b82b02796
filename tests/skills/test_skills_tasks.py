"""The paper's three tasks as skills in MuJoCo, objects within reach (`near`): the feet planted
throughout, the CLI, the noise study. The walking versions are in test_skills_walking.py."""

import importlib.util
import json
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from calfarm_kin.cli import main  # noqa: E402
from calfarm_kin.skills import (
    DONE,
    FAILED,
    RECOVER,
    Placement,
    TaskConfig,
    fixed_placements,
    placement_reachable,
    random_placement,
    run_task,
)

GRASP_ORDER = ["Search", "Approach", "Pre-align", "Extend", "Servo", "Close", "Lift-test", DONE]
NEAR = TaskConfig(near=True)


def _visited(log):
    return [tr["to"] for tr in log]


def test_cli_grasp_writes_the_phase_log(tmp_path, capsys):
    out = tmp_path / "grasp.json"
    assert (
        main(["simulate", "--scenario", "grasp", "--near", "--seed", "3", "--json", str(out)]) == 0
    )
    res = json.loads(out.read_text())
    assert res["success"] and res["fsm_succeeded"]
    assert res["all_feet_in_contact"] and res["base_drift_m"] < 0.005
    assert _visited(res["phase_log"]) == GRASP_ORDER
    times = [tr["t_s"] for tr in res["phase_log"]]
    assert times == sorted(times) and times[-1] > 1.0
    assert res["object_lift_m"] >= 0.03
    assert res["perception_error_m"]["median"] < 0.005
    assert "success: True" in capsys.readouterr().out


def test_cooperative_lift(robot):
    res = run_task(robot, "lift", seed=5, config=NEAR)
    assert res.success, res.failures
    assert _visited(res.phase_log) == [
        "Search",
        "Approach",
        "Pre-align",
        "Extend",
        "Dual-align",
        "Dual-close",
        "Dual-lift",
        DONE,
    ]
    assert res.all_feet_in_contact and res.object_lift_m >= 0.03


@pytest.mark.slow
def test_handover_left_to_right(robot):
    res = run_task(robot, "handover", seed=4, config=NEAR)
    assert res.success, res.failures
    v = _visited(res.phase_log)
    assert v[-4:] == ["Set-down", "Re-grasp", "Place", DONE]
    assert res.details["lift_held_by_right_m"] >= 0.03  # the right gripper alone held it
    assert res.details["object_moved_y_m"] < -0.05  # and put it down on its side
    assert res.all_feet_in_contact


@pytest.mark.slow
def test_object_never_seen_fails_through_recover(robot):
    """An object behind the robot is never seen: Search (near look, then yawing +-0.6 and
    +-1.2 rad) times out, Recover backs up and searches again, then Failed after the retry
    budget, each attempt named by phase and reason, the robot on its feet."""
    behind = Placement(-1.2, 0.0, 0.0)
    assert not placement_reachable(robot, "grasp", behind)
    res = run_task(robot, "grasp", behind, config=TaskConfig(max_recoveries=1))
    assert not res.success and res.failed_phase == "Search"
    assert _visited(res.phase_log).count(RECOVER) == 1 and res.phase_log[-1]["to"] == FAILED
    assert res.failures == ["Search: timeout after 14 s"] * 2
    assert res.walked_m > 0.1  # yawing in place and backing up
    assert abs(res.object_lift_m) < 1e-3 and not res.feet_planted_while_manipulating


def test_placements_are_reachable_and_fixed(robot):
    rng = np.random.default_rng(0)
    for task in ("grasp", "lift", "handover"):
        assert placement_reachable(robot, task, random_placement(task, rng, robot, near=True))
        # the filter is not vacuous: some unfiltered draws from the same box are out of reach
        draws = [random_placement(task, rng, near=True) for _ in range(200)]
        assert not all(placement_reachable(robot, task, p) for p in draws), task
    assert fixed_placements(robot, "grasp", 3, near=True) == fixed_placements(
        robot, "grasp", 3, near=True
    )
    with pytest.raises(ValueError, match="task must be one of"):
        random_placement("dance", rng)
    with pytest.raises(ValueError, match="task must be one of"):
        run_task(robot, "dance")
    with pytest.raises(ValueError, match="perceive_every"):
        TaskConfig(perceive_every=0)


def _load_study():
    path = Path(__file__).resolve().parents[2] / "analysis" / "depth_noise.py"
    spec = importlib.util.spec_from_file_location("depth_noise", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_depth_noise_study_small(robot):
    """The paper's protocol, shrunk: 2 placements x 2 noise samples at 0 and 30 mm."""
    study = _load_study()
    res = study.run_study(
        (0.0, 0.030), placements=2, samples=2, robot=robot, progress=False, near=True
    )
    lv = {r["sigma_m"]: r for r in res["levels"]}
    assert lv[0.0]["trials"] == lv[0.030]["trials"] == 4
    assert lv[0.0]["rate"] == 1.0  # noise-free: every fixed placement works
    noisy = lv[0.030]
    assert noisy["rate"] == noisy["successes"] / noisy["trials"]
    assert noisy["ci95"][0] <= noisy["rate"] <= noisy["ci95"][1]
    # the noise shows in p_g, averaged down over the marker's pixels (4.4 mm at 0, 5.5 mm at
    # 30 mm on measured state, where the estimated camera pose adds its own error)
    assert lv[0.030]["median_pg_error_m"] > lv[0.0]["median_pg_error_m"]
    lo, hi = study.wilson(3, 4)
    assert lo < 0.75 < hi
