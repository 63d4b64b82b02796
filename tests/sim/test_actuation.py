"""The actuators with realism (`sim.actuation.Actuation`): the command's latency, the motors'
torque ratings and the torque fade at rated speed.

Oracles: the time a step in the command takes to show in MuJoCo's actuator force (or the joint's
acceleration), counted in physics steps; the ratings of the hardware from the URDF the model is
built from and the design table (Go2: 23.7 N m hip and thigh, 45.43 N m knee, Unitree's URDF;
the arm: `ArmDesign`); the fade as `RealismConfig.speed_fade` describes it (linear over the last
10 % below the rated speed, the URDF velocity limit). Every check is run against realism ideal
too, where the effect must be absent, so a test that passes for the wrong reason shows up.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from calfarm_kin.sim.simulator import Simulator
from calfarm_kin.state import RealismConfig

NO_LATENCY = RealismConfig(latency_s=0.0)  # the motor limits alone


def _actuator(sim: Simulator, name: str) -> tuple[int, int]:
    """(actuator id, its joint's MuJoCo dof) of actuator `name` (the joint minus '_joint')."""
    a = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
    assert a >= 0, name
    return a, int(sim.model.jnt_dofadr[sim.model.actuator_trnid[a, 0]])


def _held(robot, q_stand, realism) -> Simulator:
    sim = Simulator(robot, realism=realism, seed=0)
    sim.place(q_stand, feedforward=False)
    sim.step(50)
    return sim


def _arrival(sim: Simulator, robot, q_stand, kind: str) -> int:
    """Physics steps from a step in the command of the left arm's yaw servo (its target, or a
    1 N m feed-forward torque) until the physics acts on it: 0 = the next step."""
    a, dof = _actuator(sim, "FL_arm_yaw")
    j = "FL_arm_yaw_joint"
    force0, acc0 = float(sim.data.actuator_force[a]), float(sim.data.qacc[dof])
    if kind == "ctrl":
        q = q_stand.copy()
        q[robot.idx_q(j)] += 0.2
        sim.command(q)
    else:
        tau = np.zeros(robot.model.nv)
        tau[robot.idx_v(j)] = 1.0
        sim.command(q_stand, tau)
    for k in range(12):
        sim.step()
        if kind == "ctrl" and abs(sim.data.actuator_force[a] - force0) > 0.5:  # 30 N m/rad
            return k
        if kind == "ff" and abs(sim.data.qacc[dof] - acc0) > 20.0:  # ~130 rad/s^2 at 1 N m
            return k
    raise AssertionError(f"the {kind} command never reached the physics")


@pytest.mark.parametrize("latency_s", [0.0, 0.012, 0.02, 0.03])
@pytest.mark.parametrize("kind", ["ctrl", "ff"])
def test_a_command_reaches_the_physics_after_the_latency(robot, q_stand, latency_s, kind):
    sim = _held(robot, q_stand, RealismConfig(latency_s=latency_s))
    dt = float(sim.model.opt.timestep)
    steps = math.ceil(latency_s / dt - 1e-9)
    assert sim.actuation.delay_steps == steps
    assert sim.actuation.latency_s == pytest.approx(steps * dt)
    assert _arrival(sim, robot, q_stand, kind) == steps


@pytest.mark.parametrize("level", ["ideal", "nominal", "harsh"])
def test_each_level_delays_by_its_own_latency(robot, q_stand, level):
    sim = _held(robot, q_stand, level)
    dt = float(sim.model.opt.timestep)
    latency = sim.realism.latency_s
    assert latency == {"ideal": 0.0, "nominal": 0.010, "harsh": 0.020}[level]
    got = _arrival(sim, robot, q_stand, "ctrl")
    assert got == math.ceil(latency / dt - 1e-9)
    assert 0.0 <= got * dt - latency < dt  # whole physics steps, never less than asked
    if level == "harsh":
        assert got == 5  # 20 ms at the 4 ms step


def test_the_controllers_read_back_their_latest_command(robot, q_stand):
    """The delay line swaps the old command in for the step only: what the controllers wrote
    is what they find in ctrl and qfrc_applied afterwards (they ramp from it)."""
    sim = _held(robot, q_stand, "harsh")
    q = q_stand.copy()
    q[robot.idx_q("FL_arm_yaw_joint")] += 0.2
    tau = np.zeros(robot.model.nv)
    tau[robot.idx_v("FR_arm_pitch_joint")] = 0.7
    sim.command(q, tau)
    ctrl, qfrc = sim.data.ctrl.copy(), sim.data.qfrc_applied.copy()
    sim.step()
    assert np.array_equal(sim.data.ctrl, ctrl)
    assert np.array_equal(sim.data.qfrc_applied, qfrc)


def _rated(robot, sim: Simulator) -> dict[str, float]:
    """Actuator name -> its rating from the URDF's joint effort limits."""
    return {
        sim.model.actuator(i).name: float(
            robot.model.effortLimit[robot.idx_v(sim.model.actuator(i).name + "_joint")]
        )
        for i in range(sim.model.nu)
    }


def test_the_ratings_are_the_hardware_s(robot, q_stand):
    sim = Simulator(robot, realism="nominal")
    rated = _rated(robot, sim)
    design = robot.design
    for leg in ("FL", "FR", "RL", "RR"):
        assert rated[f"{leg}_hip"] == rated[f"{leg}_thigh"] == 23.7  # Unitree's Go2 URDF
        assert rated[f"{leg}_calf"] == 45.43
    for p in ("FL", "FR"):
        assert rated[f"{p}_arm_pitch"] == rated[f"{p}_arm_yaw"] == design.servo_effort_nm
        assert rated[f"{p}_arm_slide"] == design.slide_effort_n
        assert rated[f"{p}_gripper"] == design.gripper_effort_n
    # what the actuation clips to is that rating, symmetric
    names = [sim.model.actuator(i).name for i in range(sim.model.nu)]
    assert np.array_equal(sim.actuation.rated[:, 1], [rated[n] for n in names])
    assert np.array_equal(sim.actuation.rated[:, 0], [-rated[n] for n in names])


def _push_everything(robot, sim: Simulator, q_stand, sign: float) -> np.ndarray:
    """Every joint's target at its range's end and its full rated feed-forward, both along
    `sign`; returns (steps, actuators) the total torque each motor applied (PD + feed-forward)."""
    m = sim.model
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    q = q_stand.copy()
    q[7:] = hi[7:] if sign > 0 else lo[7:]
    tau = sign * robot.model.effortLimit.copy()
    tau[:6] = 0.0
    sim.command(q, tau)
    dofs = m.jnt_dofadr[m.actuator_trnid[:, 0]]
    totals = []
    for _ in range(3):
        sim.step()
        totals.append(sim.data.actuator_force + sim.data.qfrc_applied[dofs])
    return np.array(totals)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_total_torque_stays_within_the_rating(robot, q_stand, sign):
    sim = _held(robot, q_stand, NO_LATENCY)
    names = [sim.model.actuator(i).name for i in range(sim.model.nu)]
    rated = np.array([_rated(robot, sim)[n] for n in names])
    totals = _push_everything(robot, sim, q_stand, sign)
    assert np.all(np.abs(totals) <= rated * (1 + 1e-9)), (totals / rated).max()
    # demand was beyond the rating: the motors that saturate give exactly it
    legs = [i for i, n in enumerate(names) if "arm" not in n and "gripper" not in n]
    assert np.allclose(totals[0, legs], sign * rated[legs])

    # no motor model: the PD and the feed-forward are each clipped to the rating, not their sum
    ideal = _held(robot, q_stand, "ideal")
    totals = _push_everything(robot, ideal, q_stand, sign)
    assert np.all(sign * totals[0, legs] > 1.2 * rated[legs])


def _fade_total(robot, sim: Simulator, q_stand, w_frac: float, sign: float) -> tuple[float, float]:
    """The left arm's yaw servo turning at w_frac of its rated speed, asked for its full torque
    along `sign`: (the total torque applied, the rating)."""
    j = "FL_arm_yaw_joint"
    a, dof = _actuator(sim, "FL_arm_yaw")
    sim.place(q_stand, feedforward=False)
    speed = float(robot.model.velocityLimit[robot.idx_v(j)])
    q = q_stand.copy()
    q[robot.idx_q(j)] += sign * 0.5  # the PD's 15 N m of demand, beyond the rating
    tau = np.zeros(robot.model.nv)
    tau[robot.idx_v(j)] = sign * 1.5
    sim.command(q, tau)
    sim.data.qvel[dof] = w_frac * speed
    sim.step()
    return float(sim.data.actuator_force[a] + sim.data.qfrc_applied[dof]), float(
        robot.model.effortLimit[robot.idx_v(j)]
    )


def _fade(w_frac: float, fade: float) -> float:
    """The share of the rating left along the motion at w_frac of the rated speed: 1 up to
    1 - fade, linear to 0 at the rated speed, 0 beyond."""
    return float(np.clip((1.0 - abs(w_frac)) / fade, 0.0, 1.0))


@pytest.mark.parametrize("w_frac", [0.0, 0.5, 0.9, 0.95, 0.98, 1.0, 1.2, -0.95])
def test_torque_fades_to_zero_at_rated_speed(robot, q_stand, w_frac):
    sim = Simulator(robot, realism=NO_LATENCY)
    fade = sim.realism.speed_fade
    assert fade == 0.1
    assert robot.model.velocityLimit[robot.idx_v("FL_arm_yaw_joint")] == (
        robot.design.servo_velocity_rad_s
    )
    for sign in (1.0, -1.0):
        total, rated = _fade_total(robot, sim, q_stand, w_frac, sign)
        along = sign * w_frac > 0  # the torque drives the motion on
        expected = sign * rated * (_fade(w_frac, fade) if along else 1.0)
        assert total == pytest.approx(expected, abs=1e-6), (w_frac, sign)


def test_no_fade_without_realism_and_the_ratings_come_back(robot, q_stand):
    ideal = Simulator(robot, realism="ideal")
    total, rated = _fade_total(robot, ideal, q_stand, 1.2, 1.0)
    assert total == pytest.approx(2 * rated)  # PD and feed-forward, each at its rating
    # the actuation narrows the model's force ranges each step; going back to ideal restores them
    sim = Simulator(robot, realism=NO_LATENCY)
    rated_range = sim.model.actuator_forcerange.copy()
    _fade_total(robot, sim, q_stand, 1.2, 1.0)
    assert not np.array_equal(sim.model.actuator_forcerange, rated_range)
    sim.set_realism("ideal", np.random.default_rng(0))
    assert np.array_equal(sim.model.actuator_forcerange, rated_range)
    assert sim.actuation is None


@pytest.mark.parametrize("level", ["nominal", "harsh"])
def test_the_torque_reading_is_what_the_motor_applied(robot, q_stand, level):
    """The motors report the torque they apply (the Go2's tau_est): the delayed feed-forward
    within its rating, not the controllers' newest command."""
    sim = _held(robot, q_stand, level)
    j = "FL_arm_yaw_joint"
    a, dof = _actuator(sim, "FL_arm_yaw")
    tau = np.zeros(robot.model.nv)
    tau[robot.idx_v(j)] = 1.0
    sim.command(q_stand, tau)
    delay = sim.actuation.delay_steps
    assert delay > 0
    for k in range(delay + 3):
        sim.step()
        read = sim.state.reading.joint_tau_nm[robot.idx_v(j) - 6]
        applied = float(sim.data.qfrc_actuator[dof])  # the PD, as the step computed it
        applied += 1.0 if k >= delay else 0.0  # the feed-forward once it arrived
        assert read == pytest.approx(applied, abs=1e-9), (k, read, applied)
