"""The same robot in MuJoCo: model built from the shipped URDF, stance holding, reach tracking.

`build_model(robot)` compiles `urdf_for_mujoco()` through `mujoco.MjSpec` and adds what a URDF
cannot say: a free base, a floor, contact settings, actuators, finger-pad friction, sites at the
pinch points and the head RGB-D camera. `Simulator` steps it with Pinocchio-ordered targets (all
conventions go through `calfarm_kin.mjconv`). `hold_configuration`, `run_stand` and `run_reach`
are the validation rollouts of `calfarm simulate`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from calfarm_kin.design import SIDES, side_prefix
from calfarm_kin.errors import CalfarmError
from calfarm_kin.model.robot import LEG_PREFIXES, Robot
from calfarm_kin.sim.conventions import ConventionMap
from calfarm_kin.sim.mjcf import FLOOR, build_model

__all__ = ["Simulator"]


class Simulator:
    """MuJoCo model + data of one robot, read and commanded in Pinocchio conventions."""

    def __init__(self, robot: Robot, model: mujoco.MjModel | None = None):
        self.robot = robot
        self.model = model if model is not None else build_model(robot)
        self.data = mujoco.MjData(self.model)
        self.conv = ConventionMap.build(robot.model, self.model)
        self.floor_geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR)
        self.foot_bodies = np.array([self._body(f"{leg}_foot") for leg in LEG_PREFIXES])
        self._foot_index = np.full(self.model.nbody, -1)
        self._foot_index[self.foot_bodies] = np.arange(len(self.foot_bodies))
        self.base_body = self._body("base")
        self.pinch_sites = {
            s: mujoco.mj_name2id(
                self.model, mujoco.mjtObj.mjOBJ_SITE, f"{side_prefix(s)}_pinch_site"
            )
            for s in SIDES
        }

    def _body(self, name: str) -> int:
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if bid < 0:
            raise CalfarmError(f"no body named {name!r} in the MuJoCo model")
        return bid

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def reset(self, q, v=None) -> None:
        """Place the robot at Pinocchio q (and v), targets = q, and compute derived quantities."""
        q = self.robot.check_q(q)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.conv.q_to_qpos(q, self.model.qpos0)
        if v is not None:
            self.data.qvel[:] = self.conv.v_to_qvel(q, v, self.data.qvel)
        self.data.ctrl[:] = self.conv.q_to_ctrl(q)
        mujoco.mj_forward(self.model, self.data)

    def q(self) -> np.ndarray:
        """Measured configuration, Pinocchio order (quaternion normalised)."""
        q = self.conv.qpos_to_q(self.data.qpos)
        q[3:7] /= np.linalg.norm(q[3:7])
        return q

    def v(self) -> np.ndarray:
        return self.conv.qvel_to_v(self.data.qpos, self.data.qvel)

    def command(self, q_target, tau_ff=None) -> None:
        """Position-actuator targets from a Pinocchio q, plus optional feed-forward joint torques.

        `tau_ff` (nv,) in Pinocchio order, e.g. `statics.stance_statics(robot, q).tau` restricted
        to the legs, is added to the joints as Go2's low-level command adds its torque term
        (clipped to the URDF effort limits); None leaves the previous feed-forward in place.
        """
        self.data.ctrl[:] = self.conv.q_to_ctrl(q_target)
        if tau_ff is not None:
            tau = np.clip(tau_ff, -self.robot.model.effortLimit, self.robot.model.effortLimit)
            self.data.qfrc_applied[:] = self.conv.joint_torque_to_qfrc(tau)

    def place(self, q_start, q_hold=None, feedforward: bool = True) -> None:
        """Reset to q_start and hold q_hold (default q_start), legs with the stance feed-forward."""
        q_hold = q_start if q_hold is None else q_hold
        self.reset(q_start)
        self.command(q_hold, self.leg_feedforward(q_hold) if feedforward else None)

    def leg_feedforward(self, q) -> np.ndarray:
        """Static stance torques of the 12 leg joints at q (zero elsewhere), Pinocchio order."""
        from calfarm_kin.model.statics import stance_statics

        tau = np.zeros(self.robot.model.nv)
        legs = [self.robot.idx_v(n) for n in self.robot.leg_joint_names()]
        tau[legs] = stance_statics(self.robot, q).tau[legs]
        return tau

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, nstep=n)

    def pinch_point(self, side: str) -> np.ndarray:
        return self.data.site_xpos[self.pinch_sites[side]].copy()

    def base_position(self) -> np.ndarray:
        return self.data.xpos[self.base_body].copy()

    def foot_positions(self) -> np.ndarray:
        """(4, 3) world positions of the FL, FR, RL, RR foot frames."""
        return self.data.xpos[self.foot_bodies].copy()

    def feet_in_contact(self) -> np.ndarray:
        """(4,) bools: does each foot (FL, FR, RL, RR) touch the floor now."""
        return self.contacts()[0]

    def non_foot_contacts(self) -> list[tuple[str, str]]:
        """Body-name pairs of every contact that is not a foot on the floor."""
        return self.contacts()[1]

    def contacts(self) -> tuple[np.ndarray, list[tuple[str, str]]]:
        """(feet touching the floor (4,), body-name pairs of every other contact), one pass."""
        touching = np.zeros(len(self.foot_bodies), dtype=bool)
        n = self.data.ncon
        if n == 0:
            return touching, []
        b1 = self.model.geom_bodyid[self.data.contact.geom1[:n]]
        b2 = self.model.geom_bodyid[self.data.contact.geom2[:n]]
        f1, f2 = self._foot_index[b1], self._foot_index[b2]
        on1 = (b2 == 0) & (f1 >= 0)  # body 0 is the world, which holds the floor
        on2 = (b1 == 0) & (f2 >= 0)
        touching[f1[on1]] = True
        touching[f2[on2]] = True
        rest = ~(on1 | on2)
        others = (
            [(self.model.body(a).name, self.model.body(b).name) for a, b in zip(b1[rest], b2[rest], strict=False)]
            if rest.any()
            else []
        )
        return touching, others
