"""The simulated sensors (`SensorModel`) and the measured state on a MuJoCo sim.

Oracles: the simulator's truth (`sim.q()`, `sim.v()`, MuJoCo's frames), physics (a robot at rest
on its feet carries its weight on them and its accelerometer reads g upwards; in free fall it
reads zero), and the noise's own statistics (std of many samples against the configured std, with
bounds loose enough for the sample size: 2000 samples give a std within a few per cent).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from calfarm_kin.sim.sensors import SensorModel
from calfarm_kin.sim.simulator import Simulator
from calfarm_kin.sim.spec import HEAD_CAMERA
from calfarm_kin.state import RealismConfig, realism_config

N = 2000  # readings for the statistical checks


def _exact() -> RealismConfig:
    """Nominal with every noise, bias, drift and resolution zero: sensors that read the truth."""
    zero = {
        f.name: 0.0
        for f in dataclasses.fields(RealismConfig)
        if f.name not in ("level", "contact_threshold_n", "speed_fade")
    }
    return dataclasses.replace(RealismConfig(), **zero)


@pytest.fixture(scope="module")
def standing(robot, q_stand):
    """A robot settled on its feet (the simulator itself on realism ideal)."""
    sim = Simulator(robot)
    sim.place(q_stand)
    sim.step(250)
    return sim


def _rot(sim: Simulator) -> np.ndarray:
    return sim.data.xmat[sim.base_body].reshape(3, 3).copy()


def _quat_rot(quat_xyzw: np.ndarray) -> np.ndarray:
    x, y, z, w = quat_xyzw
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


def _reads(sim: Simulator, cfg: RealismConfig, seed: int = 0, n: int = N):
    sensors = SensorModel(sim, cfg, np.random.default_rng(seed))
    sensors.reset()
    dt = float(sim.model.opt.timestep)
    return sensors, [sensors.read(dt) for _ in range(n)]


def _std_ok(samples: np.ndarray, std: float) -> None:
    """Each column's sample std within 15 % of `std` (2000 samples: its own spread is ~2 %)."""
    got = samples.std(axis=0)
    assert np.all(np.abs(got / std - 1.0) < 0.15), (got, std)


def test_ideal_measured_state_is_the_truth(robot, q_stand):
    sim = Simulator(robot, realism="ideal")
    assert sim.actuation is None and sim.state.sensors is None and sim.state.estimator is None
    sim.place(q_stand)
    q = q_stand.copy()
    q[robot.arm_q_indices("left")] = (0.05, -0.4, 0.3)  # something moving
    sim.command(q)
    sim.step(60)
    m, d = sim.model, sim.data
    assert np.array_equal(sim.state.q(), sim.q())
    assert np.array_equal(sim.state.v(), sim.v())
    assert np.array_equal(sim.state.position(), sim.base_position())
    xy, yaw = sim.state.base_pose()
    rot = _rot(sim)
    assert np.array_equal(xy, sim.base_position()[:2])
    assert yaw == math.atan2(rot[1, 0], rot[0, 0])
    cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, HEAD_CAMERA)
    pos, cam_rot = sim.state.camera_pose(cam)
    assert np.array_equal(pos, d.cam_xpos[cam])
    assert np.array_equal(cam_rot, d.cam_xmat[cam].reshape(3, 3))
    for side in ("left", "right"):
        assert np.array_equal(sim.state.pinch_point(side), sim.pinch_point(side))


def test_sensors_without_noise_read_the_truth(robot, standing):
    sim = standing
    _, reads = _reads(sim, _exact(), n=3)
    r = reads[-1]
    q, v = sim.q(), sim.v()
    assert np.allclose(_quat_rot(r.quat_xyzw), _rot(sim), atol=1e-12)
    assert np.array_equal(r.gyro_rad_s, v[3:6])
    assert np.array_equal(r.joint_q, q[7:])
    assert np.array_equal(r.joint_v, v[6:])
    assert r.t_s == sim.time_s
    # at rest the specific force is g, upwards, in the base frame
    assert np.allclose(r.accel_m_s2, _rot(sim).T @ [0.0, 0.0, 9.81], atol=1e-9)
    # the feet carry the robot's weight (nothing else touches the floor)
    weight = float(sim.model.body_mass.sum()) * 9.81
    assert r.foot_force_n.sum() == pytest.approx(weight, rel=0.02)
    assert np.all(r.foot_force_n > 20.0) and r.foot_contact.all()
    assert r.joint_tau_nm.shape == (robot.model.nv - 6,)


def test_nominal_noise_has_the_configured_std(robot, standing):
    sim = standing
    cfg = realism_config("nominal")
    sensors, reads = _reads(sim, cfg)
    _, exact = _reads(sim, _exact(), n=1)
    truth = exact[0]
    rot = _rot(sim)

    gyro = np.array([r.gyro_rad_s for r in reads]) - truth.gyro_rad_s
    _std_ok(gyro, cfg.gyro_noise_rad_s)
    assert np.allclose(gyro.mean(axis=0), sensors.gyro_bias, atol=5 * cfg.gyro_noise_rad_s / N**0.5)

    accel = np.array([r.accel_m_s2 for r in reads]) - truth.accel_m_s2
    _std_ok(accel, cfg.accel_noise_m_s2)
    assert np.allclose(
        accel.mean(axis=0), sensors.accel_bias, atol=5 * cfg.accel_noise_m_s2 / N**0.5
    )

    # the IMU's attitude: roll and pitch errors in the base frame, no heading drift at t0
    tilt = np.array([pin.log3(rot.T @ _quat_rot(r.quat_xyzw)) for r in reads])
    _std_ok(tilt[:, :2], cfg.tilt_noise_rad)
    assert np.allclose(
        tilt[:, :2].mean(axis=0), sensors.tilt_bias, atol=5 * cfg.tilt_noise_rad / N**0.5
    )
    assert np.abs(tilt[:, 2]).max() < 1e-4  # yaw: only the tilt's second-order coupling

    force = np.array([r.foot_force_n for r in reads]) - truth.foot_force_n
    _std_ok(force, cfg.foot_force_noise_n)
    assert np.abs(force.mean(axis=0)).max() < 5 * cfg.foot_force_noise_n / N**0.5  # no bias

    dv = np.array([r.joint_v for r in reads]) - truth.joint_v
    legs = [robot.idx_v(n) - 6 for n in robot.leg_joint_names()]
    servos = [robot.idx_v(f"{p}_arm_{j}_joint") - 6 for p in ("FL", "FR") for j in ("pitch", "yaw")]
    racks = [
        robot.idx_v(n) - 6
        for p in ("FL", "FR")
        for n in (
            f"{p}_arm_slide_joint",
            robot.gripper_joint_name("left" if p == "FL" else "right"),
        )
    ]
    _std_ok(dv[:, legs], cfg.leg_velocity_noise_rad_s)
    _std_ok(dv[:, servos], cfg.servo_velocity_rad_s)
    assert np.all(dv[:, racks] == 0.0)  # the stepper and rack positions are counted, not noisy
    assert len(legs) + len(servos) + len(racks) == dv.shape[1]


def test_harsh_noise_is_twice_nominal(standing):
    stds = {}
    for level in ("nominal", "harsh"):
        _, reads = _reads(standing, realism_config(level), seed=3)
        stds[level] = np.array([r.gyro_rad_s for r in reads]).std(axis=0)
    assert np.allclose(stds["harsh"] / stds["nominal"], 2.0, rtol=0.15)


def test_biases_differ_across_seeds_and_follow_their_std(standing):
    cfg = realism_config("nominal")
    draws = []
    for seed in range(300):
        s = SensorModel(standing, cfg, np.random.default_rng(seed))
        s.reset()
        draws.append(np.concatenate([s.gyro_bias, s.accel_bias, s.tilt_bias, [s.yaw_rate]]))
    b = np.array(draws)
    assert not np.allclose(b[0], b[1])
    assert len({tuple(row) for row in b}) == len(b)  # every seed its own biases
    for cols, std in (
        (slice(0, 3), cfg.gyro_bias_rad_s),
        (slice(3, 6), cfg.accel_bias_m_s2),
        (slice(6, 8), cfg.tilt_bias_rad),
    ):
        assert np.all(np.abs(b[:, cols].std(axis=0) / std - 1.0) < 0.2), (b[:, cols].std(0), std)
    # the heading drifts at the configured rate, either way
    assert np.allclose(np.abs(b[:, 8]), cfg.yaw_drift_rad_s)
    assert 0.3 < np.mean(b[:, 8] > 0) < 0.7
    # the same seed draws the same biases
    again = SensorModel(standing, cfg, np.random.default_rng(7))
    again.reset()
    assert np.array_equal(again.gyro_bias, b[7, :3])


def test_biases_are_constant_within_a_run_and_redrawn_by_a_reset(robot, q_stand):
    sim = Simulator(robot, realism="nominal", seed=11)
    sim.place(q_stand)
    cfg = sim.realism
    errors = []
    for _ in range(300):
        sim.step()
        errors.append(sim.state.reading.gyro_rad_s - sim.v()[3:6])
    e = np.array(errors)
    first, second = e[:150].mean(axis=0), e[150:].mean(axis=0)
    tol = 6 * cfg.gyro_noise_rad_s / 150**0.5
    assert np.allclose(first, second, atol=tol)  # one bias for the run ...
    bias = sim.state.sensors.gyro_bias.copy()
    assert np.allclose(e.mean(axis=0), bias, atol=tol)
    assert np.linalg.norm(bias) > 2 * tol  # ... which is there to see
    sim.reset(q_stand)  # a new run: new biases
    assert not np.allclose(sim.state.sensors.gyro_bias, bias)
    # and a simulator's seed fixes its sensors' draws
    twin = Simulator(robot, realism="nominal", seed=11)
    twin.place(q_stand)
    twin.step()
    rerun = Simulator(robot, realism="nominal", seed=11)
    rerun.place(q_stand)
    rerun.step()
    assert np.array_equal(twin.state.reading.gyro_rad_s, rerun.state.reading.gyro_rad_s)


def test_heading_drifts_linearly_with_time(robot, q_stand):
    sim = Simulator(robot)
    sim.place(q_stand)
    cfg = dataclasses.replace(_exact(), yaw_drift_rad_s=0.01)
    sensors = SensorModel(sim, cfg, np.random.default_rng(0))
    sensors.reset()
    dt = float(sim.model.opt.timestep)
    t0 = sim.time_s
    yaw_err = []
    for _ in range(4):
        sim.step(125)
        r = sensors.read(dt)
        rz = _quat_rot(r.quat_xyzw) @ _rot(sim).T  # the IMU's heading error about world z
        yaw_err.append((sim.time_s - t0, math.atan2(rz[1, 0], rz[0, 0])))
    for t, err in yaw_err:
        assert abs(err) == pytest.approx(0.01 * t, rel=1e-6)
    assert len({math.copysign(1.0, e) for _, e in yaw_err}) == 1  # one direction per run


def test_accelerometer_reads_zero_in_free_fall(robot, q_stand):
    sim = Simulator(robot)
    q = q_stand.copy()
    q[2] += 1.0  # a metre above its stance: nothing touches the floor for a while
    sim.place(q, feedforward=False)  # the joints held where they are: no internal forces
    sensors = SensorModel(sim, _exact(), np.random.default_rng(0))
    sensors.reset()
    dt = float(sim.model.opt.timestep)
    for _ in range(50):
        sim.step()
        r = sensors.read(dt)
        assert sim.data.ncon == 0
        assert np.linalg.norm(r.accel_m_s2) < 1e-3, r.accel_m_s2  # weightless (g: 9.81)
        assert not r.foot_contact.any() and np.all(r.foot_force_n == 0.0)
    assert sim.v()[2] < -1.0  # and it was falling


def test_encoders_quantise_to_their_resolution(robot, standing):
    sim = standing
    cfg = realism_config("nominal")
    _, reads = _reads(sim, cfg, n=1)
    r = reads[0]
    truth = sim.q()[7:]
    res = np.zeros(len(truth))
    for n in robot.leg_joint_names():
        res[robot.idx_q(n) - 7] = cfg.leg_encoder_rad
    for side, p in (("left", "FL"), ("right", "FR")):
        res[robot.idx_q(f"{p}_arm_pitch_joint") - 7] = cfg.servo_encoder_rad
        res[robot.idx_q(f"{p}_arm_yaw_joint") - 7] = cfg.servo_encoder_rad
        res[robot.idx_q(f"{p}_arm_slide_joint") - 7] = cfg.slider_step_m
        res[robot.idx_q(robot.gripper_joint_name(side)) - 7] = cfg.gripper_step_m
    assert np.all(res > 0)
    steps = r.joint_q / res
    assert np.allclose(steps, np.round(steps), atol=1e-6)  # on the encoder's grid
    assert np.all(np.abs(r.joint_q - truth) <= res / 2 + 1e-12)  # the nearest grid point
    servo = res == cfg.servo_encoder_rad
    assert np.any(r.joint_q[servo] != truth[servo])  # and the servos' coarse grid shows

    coarse = dataclasses.replace(_exact(), leg_encoder_rad=0.01)
    _, reads = _reads(sim, coarse, n=1)
    legs = [robot.idx_q(n) - 7 for n in robot.leg_joint_names()]
    got = reads[0].joint_q[legs]
    assert np.allclose(got * 100, np.round(got * 100), atol=1e-9)
    err = np.abs(got - truth[legs])
    assert np.all(err <= 0.005 + 1e-12) and err.max() > 1e-3
    assert not np.array_equal(got, truth[legs])


def _rss_mb() -> float:
    import os

    with open("/proc/self/statm", "rb") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


@pytest.mark.skipif(not __import__("os").path.exists("/proc/self/statm"), reason="Linux /proc")
def test_the_attitude_reading_does_not_leak(standing):
    # eigenpy leaked the copy of a C-order matrix in pin.Quaternion(R): 80 bytes a reading,
    # 2.4 MB over these 30 000 (a 30-minute walk reads 450 000 times)
    sensors = SensorModel(standing, realism_config("nominal"), np.random.default_rng(0))
    sensors.reset()
    rot = standing.data.xmat[standing.base_body].reshape(3, 3)
    for _ in range(2000):
        sensors._attitude(rot)
    before = _rss_mb()
    for _ in range(30000):
        sensors._attitude(rot)
    assert _rss_mb() - before < 0.8
