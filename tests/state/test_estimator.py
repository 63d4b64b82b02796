"""The base estimator against the simulator's truth: `sim.q()` / `sim.v()` are the truth,
`sim.state.q()` / `sim.state.v()` what the controllers read (the estimate on realism nominal and
harsh). Walks through `run_walk` itself; the truth and the estimate are recorded after every
physics step by wrapping `Simulator.step`.

Measured when written (seed 0): 0.5 %/m of position error on a straight 0.4 m/s walk, 0.8 %/m
on a turning one, velocity RMS error 0.01-0.02 m/s; the bounds below are several times that.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.legs import nominal_stance
from calfarm_kin.locomotion.run import WalkOptions, random_commands, run_walk
from calfarm_kin.locomotion.walk_world import load_walking_robot, walking_simulator
from calfarm_kin.model.robot import LEG_PREFIXES
from calfarm_kin.sim.simulator import Simulator
from calfarm_kin.state import BaseEstimator, LegOdometry

ERR_PER_M = 0.03  # position error per metre walked ...
ERR_FLOOR_M = 0.02  # ... plus this
VEL_RMS_M_S = 0.05
YAW_ERR_RAD = 0.02


class Recorder:
    """Truth and estimate after every `Simulator.step` call of a run."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.rows: list[dict[str, object]] = []
        step = Simulator.step
        rec = self

        def recording_step(sim: Simulator, n: int = 1, *, check: bool = True) -> None:
            step(sim, n, check=check)
            rot = sim.data.xmat[sim.base_body].reshape(3, 3)
            est = sim.state.rotation()
            rec.rows.append(
                {
                    "level": sim.realism.level,
                    "q": sim.q(),
                    "q_est": sim.state.q(),
                    "v": sim.v(),
                    "v_est": sim.state.v(),
                    "yaw": math.atan2(rot[1, 0], rot[0, 0]),
                    "yaw_est": math.atan2(est[1, 0], est[0, 0]),
                }
            )

        monkeypatch.setattr(Simulator, "step", recording_step)

    def array(self, key: str) -> np.ndarray:
        return np.array([r[key] for r in self.rows])


def _errors(rec: Recorder) -> dict[str, float]:
    q, q_est = rec.array("q"), rec.array("q_est")
    v, v_est = rec.array("v"), rec.array("v_est")
    path = float(np.sum(np.linalg.norm(np.diff(q[:, :2], axis=0), axis=1)))
    yaw = np.angle(np.exp(1j * (rec.array("yaw") - rec.array("yaw_est"))))
    return {
        "path_m": path,
        "pos_m": float(np.max(np.linalg.norm(q[:, :2] - q_est[:, :2], axis=1))),
        "height_m": float(np.max(np.abs(q[:, 2] - q_est[:, 2]))),
        "vel_rms_m_s": float(np.sqrt(np.mean(np.sum((v[:, :3] - v_est[:, :3]) ** 2, axis=1)))),
        "yaw_rad": float(np.max(np.abs(yaw))),
    }


WALKS = {
    "nominal straight": WalkOptions(vx=0.4, duration_s=3.5, realism="nominal"),
    "harsh turning": WalkOptions(vx=0.3, wz=0.4, duration_s=3.5, realism="harsh", seed=1),
    "nominal random commands": WalkOptions(
        commands=random_commands(0, 10.0), duration_s=10.0, realism="nominal", seed=2
    ),
}


@pytest.mark.parametrize("name", list(WALKS))
def test_estimate_follows_the_truth_on_a_walk(monkeypatch, name):
    opt = WALKS[name]
    rec = Recorder(monkeypatch)
    res = run_walk(options=opt)
    assert not res.fell
    assert {r["level"] for r in rec.rows} == {opt.realism}
    e = _errors(rec)
    assert e["path_m"] > 0.8, e  # it walked
    assert e["pos_m"] < ERR_PER_M * e["path_m"] + ERR_FLOOR_M, e
    assert e["vel_rms_m_s"] < VEL_RMS_M_S, e
    assert e["height_m"] < 0.02, e
    assert e["yaw_rad"] < YAW_ERR_RAD, e
    # not vacuous: the controllers read an estimate, not the truth
    assert e["pos_m"] > 1e-4 and e["vel_rms_m_s"] > 1e-4, e
    # the run's own drift report (sim.EstimatorDrift, once per tick) agrees with the recorder
    d = res.details["estimator"]
    q, q_est = rec.array("q"), rec.array("q_est")
    assert d["position_error_m"] == pytest.approx(np.linalg.norm(q[-1, :2] - q_est[-1, :2]))
    assert d["max_position_error_m"] <= e["pos_m"] + 1e-12
    assert d["walked_m"] == pytest.approx(e["path_m"], rel=0.05)
    assert d["position_error_per_m"] == pytest.approx(d["position_error_m"] / d["walked_m"])
    assert 0 < d["velocity_rms_m_s"] < VEL_RMS_M_S


def test_ideal_reads_the_truth_on_the_same_walk(monkeypatch):
    rec = Recorder(monkeypatch)
    res = run_walk(options=WalkOptions(vx=0.4, duration_s=2.0, realism="ideal"))
    assert {r["level"] for r in rec.rows} == {"ideal"}
    assert np.array_equal(rec.array("q"), rec.array("q_est"))
    assert np.array_equal(rec.array("v"), rec.array("v_est"))
    assert res.details["estimator"] is None  # nothing was estimated


def test_estimated_joints_are_the_encoders(monkeypatch):
    rec = Recorder(monkeypatch)
    run_walk(options=WalkOptions(vx=0.4, duration_s=1.0, realism="nominal"))
    q, q_est = rec.array("q"), rec.array("q_est")
    robot = load_walking_robot("calfarm")
    legs = [robot.idx_q(n) for n in robot.leg_joint_names()]
    res = 3.0e-5  # RealismConfig.leg_encoder_rad
    assert np.all(np.abs(q_est[:, legs] - q[:, legs]) <= res / 2 + 1e-12)
    assert np.all(np.abs(np.linalg.norm(q_est[:, 3:7], axis=1) - 1.0) < 1e-9)  # a unit quat


@pytest.fixture
def walker_world():
    """The walking world (sphere feet), the robot settled on its feet, realism ideal."""
    robot = load_walking_robot("calfarm")
    sim = walking_simulator(robot)
    q = nominal_stance(robot)
    sim.place(q)
    sim.step(250)
    return robot, sim


def test_leg_odometry_matches_mujoco_s_feet(walker_world):
    """Pinocchio's leg kinematics from the joints alone against MuJoCo's foot bodies."""
    robot, sim = walker_world
    legs = LegOdometry(robot)
    q, v = sim.q(), sim.v()
    pos, vel, _ = legs.feet(q[7:], v[6:])
    rot = sim.data.xmat[sim.base_body].reshape(3, 3)
    base = sim.base_position()
    assert np.allclose(pos, (sim.foot_positions() - base) @ rot, atol=1e-6)
    assert [f"{leg}_foot" for leg in LEG_PREFIXES] == [
        sim.model.body(int(b)).name for b in sim.foot_bodies
    ]
    # the feet's velocities relative to the base: the joints' motion, by finite difference
    dq = np.zeros(len(q) - 7)
    dq[robot.idx_q("FL_calf_joint") - 7] = 0.3
    dq[robot.idx_q("RR_thigh_joint") - 7] = -0.2
    h = 1e-6
    p1, _, _ = legs.feet(q[7:] + h * dq, np.zeros(len(dq)))
    p0, v0, _ = legs.feet(q[7:], dq)
    assert np.allclose(v0, (p1 - p0) / h, atol=1e-5)
    assert np.linalg.norm(v0[0]) > 0.01 and np.linalg.norm(v0[3]) > 0.01
    assert np.allclose(v0[1:3], 0.0)  # the other legs did not move


def test_the_estimate_holds_still_at_rest(walker_world):
    robot, sim = walker_world
    sim.set_realism("harsh", np.random.default_rng(4))
    sim.restart_state()
    p0 = sim.base_position()
    sim.step(500)  # 2 s standing
    err = np.linalg.norm(sim.state.position() - sim.base_position())
    assert err < 0.01, err  # measured: 2 mm, most of it in height
    assert np.linalg.norm(sim.base_position() - p0) < 2e-3  # the truth stood still too
    assert np.linalg.norm(sim.state.v()[:3]) < 0.05


def test_bad_input_to_the_estimator(walker_world):
    robot, sim = walker_world
    sim.set_realism("nominal", np.random.default_rng(0))
    est = BaseEstimator(robot, 0.02)
    reading = sim.state.reading
    assert reading is not None
    with pytest.raises(CalfarmError, match="3-vectors"):
        est.reset(reading, [0.0, 0.0], [0.0, 0.0, 0.0])
    est.reset(reading, sim.base_position(), np.zeros(3))
    for dt in (0.0, -0.004, float("nan")):
        with pytest.raises(CalfarmError, match="dt_s must be > 0"):
            est.update(reading, dt)
    est.update(reading, 0.004)
    assert np.allclose(est.position(), sim.base_position(), atol=0.01)
