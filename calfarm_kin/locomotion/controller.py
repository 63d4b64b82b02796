"""The default walking controller: trot, Raibert footholds, swing curves, balance-QP stance.

Each 50 Hz step reads the measured state (`Simulator.state`: the base estimator on the
simulated sensors, or the truth with realism 'ideal'),
advances the gait clock and the desired base pose (integrated command, kept within a few cm of
the measured base), then
- stance feet: ground forces from the balance QP (`balance.balance_qp`) on the centroidal model
  of the full robot (arm masses and the heavier calves included, Pinocchio CCRBA), mapped to leg
  torques tau = h_legs - J^T f; their joint targets hold the touchdown spot under the desired base;
- swing feet: joint targets from leg IK of the swing curve towards the Raibert foothold,
  feed-forward = the leg's own gravity/Coriolis.
Arm joints keep the targets given at `reset` (the hold pose by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.balance import BalanceQP
from calfarm_kin.locomotion.footholds import raibert_foothold
from calfarm_kin.locomotion.gait import GaitSchedule, trot
from calfarm_kin.locomotion.ground import GroundPlane, Touchdowns
from calfarm_kin.locomotion.interface import (
    CommandLimits,
    LegCommand,
    VelocityCommand,
    check_command,
)
from calfarm_kin.locomotion.legs import LegKinematics, nominal_stance
from calfarm_kin.locomotion.params import loco_param
from calfarm_kin.locomotion.payload_model import with_payload
from calfarm_kin.locomotion.swing import swing_position
from calfarm_kin.locomotion.tick_math import cross3
from calfarm_kin.model.robot import Robot
from calfarm_kin.sim.config import DEFAULT_SIM

if TYPE_CHECKING:
    from calfarm_kin.sim.simulator import Simulator

__all__ = ["WalkerOptions", "ModelBasedWalker"]

_LEGS = np.arange(4)[:, None]


@dataclass(frozen=True)
class WalkerOptions:
    control_hz: float = 50.0
    gait: GaitSchedule | None = None
    clearance_m: float = field(default_factory=lambda: loco_param("swing_clearance_m"))
    limits: CommandLimits = field(default_factory=CommandLimits)
    qp_solver: str = "daqp"
    payload_kg: float = 0.0  # a held object the model adds at the pinch point
    payload_side: str = "left"
    # how far the desired base may lead the measured one (None: `max_pos_error_m`)
    max_pos_error_m: float | None = None
    # sense the ground with the feet (`ground.py`: touchdowns, the ground plane, lean, a swing
    # that lifts before it moves and lands by touch); False: the flat floor at z = 0, as the
    # skills' planted manipulation was tuned on
    sense_ground: bool = True
    # the balance QP's wrench from the whole robot's momentum rate, the swing legs' planned
    # accelerations included (False: the trunk's alone, as the flat-floor walker was tuned)
    swing_dynamics: bool = True
    # on a zero command the feet plant at the next touchdown and the trot waits (False: it
    # trots on the spot, as the skills expect: they plant the stance themselves)
    stand_when_idle: bool = True

    @classmethod
    def flat_floor(cls, **kw: object) -> WalkerOptions:
        """The flat-floor walker of the skills: floor at z = 0, the flat swing (`flat_*`)."""
        kw.setdefault("clearance_m", loco_param("flat_clearance_m"))
        return cls(sense_ground=False, swing_dynamics=False, stand_when_idle=False, **kw)  # type: ignore[arg-type]


def _yaw(rot: NDArray[np.float64]) -> float:
    return float(np.arctan2(rot[1, 0], rot[0, 0]))


def _rz(yaw: float) -> NDArray[np.float64]:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class ModelBasedWalker:
    """Trot controller behind the `Locomotion` interface (see module docstring)."""

    def __init__(self, robot: Robot, *, options: WalkerOptions | None = None) -> None:
        self.options = options or WalkerOptions()
        self.robot = robot
        self.model_robot = with_payload(robot, self.options.payload_kg, self.options.payload_side)
        self.legs = LegKinematics(self.model_robot)
        self._cm_data = self.model_robot.model.createData()
        self.balance = BalanceQP(solver=self.options.qp_solver)
        self.gait = self.options.gait or trot()
        self.control_hz = self.options.control_hz
        self.dt = 1.0 / self.control_hz
        self.mass_kg = float(sum(i.mass for i in self.model_robot.model.inertias))
        q0 = nominal_stance(robot)
        self.height_m = float(q0[2])
        self.feet_base0 = self.legs.feet_in_base(q0)  # nominal foot spots, base frame
        self.cmd = check_command(0.0, 0.0, 0.0, limits=self.options.limits)
        self.last_clipped: tuple[str, ...] = ()
        self.q_hold = q0
        leg_v = set(self.legs.v_idx.ravel())
        # N m s/rad the MuJoCo legs' kv and joint damping put on the joint velocities
        self._joint_damping = DEFAULT_SIM.leg_kv_nms_rad + DEFAULT_SIM.leg_damping_nms_rad
        self.arm_v = np.array(
            [
                robot.idx_v(n)
                for n in robot.model.names[2:]
                if robot.idx_v(n) not in leg_v and robot.model.joints[robot.joint_id(n)].nv == 1
            ],
            dtype=int,
        )
        self._reset_state()

    def _reset_state(self) -> None:
        self.t_s = 0.0
        self.v_ref = np.zeros(3)
        self.p_des = np.zeros(3)
        self.yaw_des = 0.0
        self.was_stance = np.ones(4, bool)
        self.liftoff = np.zeros((4, 3))
        self.anchor = np.zeros((4, 3))  # world spot each stance foot holds
        self.q_legs_target: NDArray[np.float64] | None = None
        self.dq_des_prev = np.zeros((4, 3))
        self.stance_prev = np.ones(4, bool)
        self.steady_prev = np.zeros(4, bool)
        self.last_forces = np.zeros((4, 3))
        self.speed_m_s = 0.0  # measured horizontal base speed
        self.clock_rate = 1.0  # the gait clock's rate this tick (`_clock_rate`)
        self.standing = False  # feet planted on a zero command (`_idle_stand`)
        self.lift = np.zeros(4)  # each swing's lift-first fraction (`_lift_fraction`)
        self.touch = Touchdowns(ground=np.zeros((4, 3)))
        self.ground = GroundPlane(np.zeros(2), 0.0, np.zeros(2))
        self.ground_height_m = 0.0  # the filtered ground plane: height under the base, slope
        self.ground_slope = np.zeros(2)
        # scale of the capture-point feedback of the footholds; a caller stopping in place sets
        # it to 0 so the last steps land on the nominal spots instead of following the sway
        self.foothold_feedback = 1.0
        # stopping in place: the last swings land on the nominal spots about the reference pose
        # (p_des, yaw_des), not about the swaying base, so the planted base settles where the
        # caller steered the reference
        self.land_on_reference = False
        self._r_des_memo: tuple[tuple[float, ...], NDArray[np.float64]] | None = None

    # -- interface ---------------------------------------------------------------------------

    def reset(self, sim: Simulator, *, q_hold: ArrayLike | None = None) -> None:
        """Start from the simulator's current state; arms hold `q_hold`'s arm joints."""
        self._reset_state()
        q = sim.state.q()
        self.q_hold = np.array(q if q_hold is None else q_hold, float)
        rot = pin.Quaternion(q[3:7]).toRotationMatrix()
        self.p_des = q[:3].copy()
        self.p_des[2] = self.height_m
        self.yaw_des = _yaw(rot)
        self.legs.update(q, sim.state.v())
        self.anchor = self.legs.foot_positions()
        self.touch = Touchdowns(ground=self.anchor.copy())
        self.ground = self.touch.plane(self.legs.radius_m)
        self.ground_height_m = self.ground.at(q[:2])
        self.ground_slope = self.ground.slope.copy()
        self.p_des[2] = self.ground_height_m + self.height_m
        self.q_legs_target = q[self.legs.q_idx].copy()

    def hold(self, q: ArrayLike) -> None:
        """New arm (and gripper) targets from a full q, e.g. the IK's; the legs keep walking."""
        self.q_hold = self.robot.check_q(q).copy()

    def command(self, vx: float, vy: float, wz: float) -> VelocityCommand:
        """Set the body velocity command; NaN raises CalfarmError, beyond limits is clipped."""
        self.cmd = check_command(vx, vy, wz, limits=self.options.limits)
        self.last_clipped = self.cmd.clipped
        return self.cmd

    # -- the step ----------------------------------------------------------------------------

    def step(self, sim: Simulator) -> LegCommand:
        if self.q_legs_target is None:
            raise CalfarmError("ModelBasedWalker.step before reset(sim): no leg targets yet")
        q, v = sim.state.q(), sim.state.v()
        lk = self.legs
        lk.update(q, v)
        rot = pin.Quaternion(q[3:7]).toRotationMatrix()
        v_world = rot @ v[:3]
        w_world = rot @ v[3:6]
        self._advance_reference(q, rot)
        self.speed_m_s = float(np.hypot(v_world[0], v_world[1]))

        self.clock_rate = self._clock_rate(v_world)
        t_next = self.t_s + self.dt * self.clock_rate
        stance = self.gait.in_stance(self.t_s)
        if self._idle_stand(stance):
            stance = np.ones(4, bool)
            t_next = self.t_s  # the clock waits at the touchdown it stopped on
        feet = lk.foot_positions()
        self._contacts(sim, q, stance, feet)
        loaded = stance & ~self.touch.probing

        targets_world = self._foot_targets(q, rot, v_world, stance, t_next)

        # joint targets: stance feet under the desired base, swing feet under the predicted base
        r_des = self._r_des()
        base_next = q[:3] + v_world * self.dt
        tb = np.empty((4, 3))
        p_b = self.p_des + np.array([*(self.v_ref_world()[:2] * self.dt), 0.0])
        for i in range(4):
            if stance[i]:
                tb[i] = r_des.T @ (targets_world[i] - p_b)
            else:
                tb[i] = rot.T @ (targets_world[i] - base_next)
        guess = q.copy()
        guess[lk.q_idx] = self.q_legs_target
        q_new = lk.ik_base_frame(guess, tb)
        # Go2's command carries a joint-velocity target; the simulator's actuators damp the
        # joint velocity itself, so the velocity target becomes the torque that cancels that
        # damping (without it a 0.25 s swing reaches only half its height)
        dq_des = (q_new - self.q_legs_target) / self.dt
        self.q_legs_target = q_new
        # the legs' planned accelerations (legs that switched contact this tick or the last have
        # none that means anything)
        qdd = np.zeros(self.robot.model.nv)
        steady = (stance == self.stance_prev)[:, None] & self.steady_prev[:, None]
        qdd[lk.v_idx] = np.where(steady, (dq_des - self.dq_des_prev) / self.dt, 0.0)
        forces = self._stance_forces(q, v, rot, v_world, w_world, feet, loaded, qdd, stance)

        jac_t = lk.contact_jacobians()[_LEGS, :, lk.v_idx]  # (leg, joint, xyz): J^T, own joints
        tau = np.zeros(self.robot.model.nv)
        tau_contact = (jac_t @ forces[:, :, None])[..., 0]
        tau[lk.v_idx] = lk.nle[lk.v_idx] - tau_contact + self._joint_damping * dq_des
        # the arms hold their targets; their servos get the torque the model says holding them
        # takes: gravity / Coriolis of the arm links and any payload, plus the reaction to the
        # planned leg accelerations (a swinging calf would otherwise swing the arm on it)
        self.steady_prev = stance == self.stance_prev
        self.stance_prev = stance.copy()
        self.dq_des_prev = dq_des
        inverse = lk.inverse_dynamics(q, v, qdd)
        tau[self.arm_v] = inverse[self.arm_v]
        if self.options.swing_dynamics:  # swing legs: their planned accelerations' torques too
            cols = lk.v_idx[~stance].ravel()
            tau[cols] = inverse[cols] + self._joint_damping * dq_des[~stance].ravel()
        q_target = self.q_hold.copy()
        q_target[lk.q_idx] = self.q_legs_target
        self.t_s = t_next
        self.last_forces = forces
        return LegCommand(q_target=q_target, tau_ff=tau, contact_plan=stance)

    def _contacts(
        self,
        sim: Simulator,
        q: NDArray[np.float64],
        stance: NDArray[np.bool_],
        feet: NDArray[np.float64],
    ) -> None:
        """Lift-offs and touchdowns of this tick: where each swing starts and its lift, the
        stance spots (sensed, or on the flat floor), then the plan becomes the last one."""
        lift_now = self._lift_fraction()
        for i in range(4):
            if self.was_stance[i] and not stance[i]:
                self.liftoff[i] = feet[i]
                self.lift[i] = lift_now
        # a swing's lift may shrink (pushed, step out now) but never grow: its profile would
        # pull the foot back mid-swing
        self.lift = np.minimum(self.lift, lift_now)
        if not self.options.sense_ground:
            for i in np.flatnonzero(stance & ~self.was_stance):
                self.anchor[i] = feet[i]
                self.anchor[i, 2] = self.legs.radius_m
        else:
            self._sense_ground(sim, q, stance, feet)
        self.was_stance = stance

    def _sense_ground(
        self,
        sim: Simulator,
        q: NDArray[np.float64],
        stance: NDArray[np.bool_],
        feet: NDArray[np.float64],
    ) -> None:
        """Touchdowns from the foot sensors (above `touchdown_force_n`, or 3 sigma of the
        sensors' stated noise), then the ground plane of the latest ones, low-passed into the
        height and slope the base follows (a touchdown on a step moves them by steps)."""
        self.touch.update(
            stance,
            self.was_stance,
            self.gait.swing_progress(self.t_s),
            sim.state.foot_force_n(),
            feet,
            self.anchor,
            self.dt,
            max(loco_param("touchdown_force_n"), 3.0 * sim.state.cfg.foot_force_noise_n),
            0.95 - self.lift,
        )
        self.ground = self.touch.plane(self.legs.radius_m)
        a = min(1.0, self.dt / loco_param("ground_filter_s"))
        self.ground_height_m += a * (self.ground.at(q[:2]) - self.ground_height_m)
        self.ground_slope += a * (self.ground.slope - self.ground_slope)

    def _momentum_rate(
        self,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        rot: NDArray[np.float64],
        acc: NDArray[np.float64],
        alpha: NDArray[np.float64],
        qdd: NDArray[np.float64],
        planned: NDArray[np.bool_],
    ) -> NDArray[np.float64]:
        """(6,) rate of the whole robot's centroidal momentum (force; moment about the CoM) for
        the desired base accelerations and the swing legs' planned joint accelerations: a fast
        swing's reaction on the trunk is then in the wrench the stance feet must make."""
        a = np.zeros(self.robot.model.nv)
        w_b = v[3:6]
        a[0:3] = rot.T @ acc - cross3(w_b, v[0:3])  # Pinocchio's spatial base acceleration
        a[3:6] = rot.T @ alpha
        # a swing foot planted early stopped where it touched: its targets' jump is no motion
        flying = ~planned & ~(self.touch.planted if self.options.sense_ground else False)
        swing = self.legs.v_idx[flying].ravel()
        a[swing] = qdd[swing]
        dh = pin.computeCentroidalMomentumTimeVariation(
            self.model_robot.model, self._cm_data, q, v, a
        )
        rate: NDArray[np.float64] = dh.vector  # [linear; angular], a copy
        return rate

    def _idle_stand(self, stance: NDArray[np.bool_]) -> bool:
        """Whether the feet stay planted this tick: with `stand_when_idle`, a zero command
        plants the feet at the next touchdown (all four down; the base then settles onto the
        reference over them), and any command lifts the next pair at once."""
        if not self.options.stand_when_idle:
            return False
        idle = not np.any(self.cmd.as_array())
        if self.standing:
            self.standing = idle
        else:
            touchdown = bool(np.any(stance & ~self.was_stance))
            self.standing = idle and touchdown and self.speed_m_s < loco_param("stand_speed_m_s")
        return self.standing

    def _clock_rate(self, v_world: NDArray[np.float64]) -> float:
        """How fast the gait clock runs: pushed off the commanded velocity by more than
        `step_up_error_m_s`, the trot steps faster (up to `step_up_rate` x at twice that error),
        so a stance stretched sideways by a kick is relieved sooner."""
        if not self.options.sense_ground:
            return 1.0
        vc = self.v_ref_world()
        err = float(np.hypot(v_world[0] - vc[0], v_world[1] - vc[1]))
        e0 = loco_param("step_up_error_m_s")
        return 1.0 + (loco_param("step_up_rate") - 1.0) * float(np.clip(err / e0 - 1.0, 0.0, 1.0))

    def _lift_fraction(self) -> float:
        """The lift-first swing is for stepping over edges at walking pace; it fades out above
        `lift_fade_m_s` of commanded or measured speed (its horizontal motion, squeezed into
        less of the swing, is faster: pushed, the feet must step out at once)."""
        vx, vy = self.v_ref[:2].tolist()  # scalars: np.linalg.norm's and np.clip's values
        speed = max(math.sqrt(vx * vx + vy * vy), self.speed_m_s)
        fade = min(max(2.0 - speed / loco_param("lift_fade_m_s"), 0.0), 1.0)
        return loco_param("swing_lift_fraction") * fade

    def _r_des(self) -> NDArray[np.float64]:
        """Desired base rotation: the reference yaw, leaning into the ground's slope."""
        key = (self.yaw_des, *self.ground_slope.tolist())
        if self._r_des_memo is not None and self._r_des_memo[0] == key:
            return self._r_des_memo[1]  # asked twice a tick of the same reference
        c, s = np.cos(self.yaw_des), np.sin(self.yaw_des)
        gx, gy = self.ground_slope
        ahead, left = c * gx + s * gy, -s * gx + c * gy  # slope along the heading, to the left
        lean = loco_param("terrain_lean")
        pitch, roll = -lean * np.arctan(ahead), lean * np.arctan(left)
        rot: NDArray[np.float64] = _rz(self.yaw_des) @ pin.rpy.rpyToMatrix(roll, pitch, 0.0)
        rot.flags.writeable = False  # shared by the memo's callers
        self._r_des_memo = (key, rot)
        return rot

    def v_ref_world(self) -> NDArray[np.float64]:
        c, s = math.cos(self.yaw_des), math.sin(self.yaw_des)
        vx, vy = self.v_ref[:2].tolist()
        return np.array([c * vx - s * vy, s * vx + c * vy, 0.0])

    def _advance_reference(self, q: NDArray[np.float64], rot: NDArray[np.float64]) -> None:
        step = loco_param("cmd_accel_m_s2") * self.dt
        self.v_ref += np.clip(self.cmd.as_array() - self.v_ref, -step, step)
        self.yaw_des += self.v_ref[2] * self.dt
        self.p_des += self.v_ref_world() * self.dt
        # the desired base stays within reach of the measured one (no wind-up after a push);
        # not while a stop lands the feet about it: the carry trot's trunk runs up to 6 cm
        # ahead of its reference, and the cap then dragged the spot the stop was aimed at
        err = self.p_des[:2] - q[:2]
        cap = self.options.max_pos_error_m or loco_param("max_pos_error_m")
        n = math.sqrt(err.dot(err))  # np.linalg.norm's value
        if n > cap and not self.land_on_reference:
            self.p_des[:2] = q[:2] + err * cap / n
        yaw = _yaw(rot)
        ey = float(np.angle(np.exp(1j * (self.yaw_des - yaw))))
        cap_y = loco_param("max_yaw_error_rad")
        self.yaw_des = yaw + min(max(ey, -cap_y), cap_y)  # np.clip's value
        self.p_des[2] = self.ground_height_m + self.height_m

    def _stance_forces(
        self,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        rot: NDArray[np.float64],
        v_world: NDArray[np.float64],
        w_world: NDArray[np.float64],
        feet: NDArray[np.float64],
        stance: NDArray[np.bool_],
        qdd: NDArray[np.float64],
        planned: NDArray[np.bool_],
    ) -> NDArray[np.float64]:
        lk = self.legs
        com = lk.data.com[0]
        vcom = lk.data.vcom[0]
        v_des = self.v_ref_world()
        acc = np.zeros(3)
        acc[:2] = loco_param("kp_xy_1_s2") * (self.p_des[:2] - q[:2]) + loco_param("kd_xy_1_s") * (
            v_des[:2] - vcom[:2]
        )
        acc[2] = (
            loco_param("kp_height_1_s2") * (self.p_des[2] - q[2])
            - loco_param("kd_height_1_s") * vcom[2]
        )
        r_des = self._r_des()
        e_rot = pin.log3(r_des @ rot.T)
        w_des = np.array([0.0, 0.0, self.v_ref[2]])
        alpha = loco_param("kp_att_1_s2") * e_rot + loco_param("kd_att_1_s") * (w_des - w_world)
        if self.options.swing_dynamics:
            wrench = self._momentum_rate(q, v, rot, acc, alpha, qdd, planned)
        else:
            inertia = lk.data.Ig.inertia
            wrench = np.concatenate([self.mass_kg * acc, inertia @ alpha])
        wrench[2] += self.mass_kg * 9.81
        contact = feet.copy()
        contact[:, 2] -= lk.radius_m
        res = self.balance.solve(contact - com, stance, wrench)
        return res.forces_n

    def _foot_targets(
        self,
        q: NDArray[np.float64],
        rot: NDArray[np.float64],
        v_world: NDArray[np.float64],
        stance: NDArray[np.bool_],
        t_next: float,
    ) -> NDArray[np.float64]:
        """(4, 3) world foot-frame targets at the end of this tick."""
        out: NDArray[np.float64] = self.anchor.copy()
        yaw_r = _rz(_yaw(rot))
        v_cmd_w = self.v_ref_world()[:2]
        swing_left = self.gait.swing_remaining_s(self.t_s)
        s_next = self.gait.swing_progress(self.t_s) + self.dt * self.clock_rate / max(
            self.gait.swing_s, 1e-9
        )
        origin = q[:3]
        if self.land_on_reference:
            origin, yaw_r = self.p_des, _rz(self.yaw_des)
        sensed = self.options.sense_ground
        reach_down = loco_param("reach_down_m") if sensed else 0.0
        for i in range(4):
            if stance[i] or (sensed and self.touch.planted[i]):
                continue
            hip = origin + yaw_r @ np.array([*self.feet_base0[i, :2], 0.0])
            land = raibert_foothold(
                hip[:2],
                v_world[:2],
                v_cmd_w,
                self.v_ref[2],
                self.gait.stance_s,
                swing_left[i],
                base_xy_world=q[:2],
                gain_s=loco_param("raibert_gain_s") * self.foothold_feedback,
            )
            z_end = self.ground.at(land) + self.legs.radius_m - reach_down
            end = np.array([land[0], land[1], z_end])
            out[i] = swing_position(
                self.liftoff[i],
                end,
                min(s_next[i], 1.0),
                clearance_m=self.options.clearance_m,
                lift_fraction=float(self.lift[i]) if sensed else 0.0,
            )
        return out
