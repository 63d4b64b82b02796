"""The tasks on measured state: `TaskConfig.realism` reaches the task's simulator and is recorded
in the result, and a grasp whose marker vanishes for good after it was seen fails cleanly.

The task's world is observed through a `TaskWorld` subclass put in `run_task`'s place (the
marker hidden when the manipulation begins, the truth and the estimate recorded every tick).
"""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

import calfarm_kin.skills.tasks.run as task_run
from calfarm_kin.skills import FAILED, TaskConfig, run_task
from calfarm_kin.skills.world import TaskWorld

SEED = 3  # a near grasp that succeeds on every level (tests/skills/test_skills_tasks.py)


class Watched(TaskWorld):
    """A task world that records the true and the measured configuration after every tick and,
    with `hide_at_extend`, makes the object's markers invisible once the arms start out."""

    hide_at_extend = False
    last: Watched | None = None

    def __init__(self, *args, **kwargs) -> None:
        self.q_true: list[np.ndarray] = []
        self.q_measured: list[np.ndarray] = []
        self.hidden_at_s: float | None = None
        super().__init__(*args, **kwargs)
        Watched.last = self

    def begin_manipulation(self) -> None:
        super().begin_manipulation()
        if self.hide_at_extend and self.hidden_at_s is None:
            for name in self.obj.markers:
                g = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_GEOM, name)
                self.m.geom_rgba[g, 3] = 0.0  # the renderer skips fully transparent geoms
            self.hidden_at_s = self.t

    def step(self) -> None:
        super().step()
        self.q_true.append(self.sim.q())
        self.q_measured.append(self.sim.state.q())


@pytest.fixture
def watched(monkeypatch):
    monkeypatch.setattr(task_run, "TaskWorld", Watched)
    Watched.hide_at_extend, Watched.last = False, None
    return Watched


def test_task_config_defaults_to_nominal_and_takes_the_level_s_camera():
    assert TaskConfig().realism == "nominal"
    assert TaskConfig(realism="ideal").depth_noise == 0.0
    assert TaskConfig(realism="nominal").depth_noise == pytest.approx(0.010)
    assert TaskConfig(realism="harsh").depth_noise == pytest.approx(0.020)
    assert TaskConfig(realism="harsh", depth_noise_m=0.0).depth_noise == 0.0


def test_realism_reaches_the_task_and_is_recorded(robot, watched):
    """Ideal and nominal on the same placement and the same (zero) depth noise: only the robot's
    sensors and actuators differ, and the runs differ with them."""
    res, worlds = {}, {}
    for level in ("ideal", "nominal"):
        cfg = TaskConfig(near=True, realism=level, depth_noise_m=0.0)
        res[level] = run_task(robot, "grasp", seed=SEED, config=cfg)
        worlds[level] = watched.last
        assert res[level].success, res[level].failures
        assert res[level].realism == level
        d = res[level].to_dict()
        assert d["realism"] == level and json.loads(json.dumps(d))["realism"] == level
        assert worlds[level].sim.realism.level == level
    ideal, nominal = worlds["ideal"], worlds["nominal"]
    assert np.array_equal(np.array(ideal.q_true), np.array(ideal.q_measured))
    base_err = np.abs(np.array(nominal.q_true)[:, :3] - np.array(nominal.q_measured)[:, :3])
    assert base_err.max() > 1e-4  # the skills read an estimate ...
    assert base_err.max() < 0.02  # ... a good one
    # and what they did with it differs: the perception (camera placed by the estimate)
    assert res["ideal"].perception_error_m != res["nominal"].perception_error_m
    # not by chance: the same level twice is the same run
    cfg = TaskConfig(near=True, realism="ideal", depth_noise_m=0.0)
    again = run_task(robot, "grasp", seed=SEED, config=cfg)
    assert again.perception_error_m == res["ideal"].perception_error_m
    assert again.phase_log == res["ideal"].phase_log


def _within_limits(robot, qs: list[np.ndarray], tol: float) -> float:
    """The largest excursion of any joint beyond its URDF range over the run [rad or m]."""
    q = np.array(qs)[:, 7:]
    lo, hi = robot.model.lowerPositionLimit[7:], robot.model.upperPositionLimit[7:]
    worst = float(max(np.max(lo - q), np.max(q - hi)))
    assert worst < tol, worst
    return worst


def test_grasp_fails_cleanly_when_the_marker_is_lost_for_good(robot, watched):
    """The marker is seen (Search, Approach, Pre-align succeed), then vanishes as the arm goes
    out: Servo loses it, and with no recovery allowed the skill fails naming the loss."""
    watched.hide_at_extend = True
    cfg = TaskConfig(near=True, max_recoveries=0, max_time_s=10.0)
    res = run_task(robot, "grasp", seed=SEED, config=cfg)  # no exception
    w = watched.last
    assert w.hidden_at_s is not None
    visited = [tr["to"] for tr in res.phase_log]
    assert visited[:4] == ["Search", "Approach", "Pre-align", "Extend"]  # seen before
    assert res.perception_error_m["n"] > 0
    assert visited[-1] == FAILED and res.failed_phase == "Servo"
    assert res.failures == ["Servo: target lost"]
    assert "target lost" in res.phase_log[-1]["reason"]
    assert not res.success and not res.fsm_succeeded
    assert "stopped" not in res.details  # it ended on its own, before max_time_s
    assert res.sim_time_s < cfg.max_time_s
    assert abs(res.object_lift_m) < 0.005
    assert res.all_feet_in_contact and np.array(w.q_true)[:, 2].min() > 0.25
    _within_limits(robot, w.q_true, 2e-3)  # MuJoCo's soft limits: a fraction of a mrad
    json.dumps(res.to_dict())


@pytest.mark.slow
def test_lost_marker_after_a_recovery_fails_in_search(robot, watched):
    """With a retry, Recover backs off and Search looks again for the still invisible marker:
    it times out and the skill fails, each attempt named (about 5 s)."""
    watched.hide_at_extend = True
    res = run_task(robot, "grasp", seed=SEED, config=TaskConfig(near=True, max_recoveries=1))
    assert not res.success and res.recoveries == 1
    assert res.failures[0] == "Servo: target lost"
    assert res.failures[-1].startswith("Search: timeout")
    assert res.phase_log[-1]["to"] == FAILED
    assert np.array(watched.last.q_true)[:, 2].min() > 0.25  # on its feet throughout
    _within_limits(robot, watched.last.q_true, 2e-3)
