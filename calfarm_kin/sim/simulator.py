"""The same robot in MuJoCo: model built from the shipped URDF, stance holding, reach tracking.

`build_model(robot)` compiles `urdf_for_mujoco()` through `mujoco.MjSpec` and adds what a URDF
cannot say: a free base, a floor, contact settings, actuators, finger-pad friction, sites at the
pinch points and the head RGB-D camera. `Simulator` steps it with Pinocchio-ordered targets (all
conventions go through `calfarm_kin.mjconv`). `hold_configuration`, `run_stand` and `run_reach`
are the validation rollouts of `calfarm simulate`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from calfarm_kin.design import SIDES, side_prefix
from calfarm_kin.errors import CalfarmError, SimulationError
from calfarm_kin.model.robot import LEG_PREFIXES, Robot
from calfarm_kin.sim.actuation import Actuation
from calfarm_kin.sim.config import DEFAULT_SIM, SimConfig
from calfarm_kin.sim.conventions import ConventionMap
from calfarm_kin.sim.measured import MeasuredState
from calfarm_kin.sim.spec import FLOOR, build_model
from calfarm_kin.sim.terrain import Terrain
from calfarm_kin.state.realism import RealismConfig, realism_config

__all__ = ["Simulator"]

_DIVERGENCE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)
_WARNING_INDEX = np.array([int(k) for k in _DIVERGENCE_WARNINGS])
_WARNING_NAMES = {
    mujoco.mjtWarning.mjWARN_BADQPOS: "qpos",
    mujoco.mjtWarning.mjWARN_BADQVEL: "qvel",
    mujoco.mjtWarning.mjWARN_BADQACC: "qacc",
}
_SQRT3 = math.sqrt(3.0)


class Simulator:
    """MuJoCo model + data of one robot, read and commanded in Pinocchio conventions.

    `q()`, `v()` and the body positions are the simulator's truth (analysis, verdicts, tests);
    the controllers read `state` (a `MeasuredState`): the truth with realism 'ideal' (the
    default here), else the base estimator on the simulated sensors, with the commands
    delayed and the motors limited as `set_realism` describes.
    """

    def __init__(
        self,
        robot: Robot,
        model: mujoco.MjModel | None = None,
        sim: SimConfig = DEFAULT_SIM,
        *,
        realism: str | RealismConfig = "ideal",
        seed: int = 0,
    ):
        self.robot = robot
        self.sim_config = sim
        self.model = model if model is not None else build_model(robot, sim=sim)
        self.data = mujoco.MjData(self.model)
        self.conv = ConventionMap.build(robot.model, self.model)
        self.floor_geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR)
        # the ground the model was built on (`walk_world.walking_simulator` sets it): its heights
        # are for judges and start poses; the controllers walk blind
        self.terrain = Terrain("flat", 0.0)
        self.foot_bodies = np.array([self._body(f"{leg}_foot") for leg in LEG_PREFIXES])
        self._foot_index = np.full(self.model.nbody, -1)
        self._foot_index[self.foot_bodies] = np.arange(len(self.foot_bodies))
        # per geom, as lists for the per-contact look-ups: foot index (-1: none), body (0: world)
        self._geom_foot = self._foot_index[self.model.geom_bodyid].tolist()
        self._geom_body = self.model.geom_bodyid.tolist()
        self.base_body = self._body("base")
        self.pinch_sites = {
            s: mujoco.mj_name2id(
                self.model, mujoco.mjtObj.mjOBJ_SITE, f"{side_prefix(s)}_pinch_site"
            )
            for s in SIDES
        }
        self._warnings_seen = (0,) * len(_DIVERGENCE_WARNINGS)
        self._max_kinetic_j = (
            0.5 * float(self.model.body_mass.sum()) * sim.sim_max_body_speed_m_s**2
        )
        self.rated_forcerange = self.model.actuator_forcerange.copy()
        self.set_realism(realism, np.random.default_rng(seed))

    def set_realism(self, realism: str | RealismConfig, rng: np.random.Generator) -> None:
        """Sensors and actuators for the next runs: 'ideal' (truth, no latency), 'nominal' or
        'harsh' (`state.RealismConfig`); the sensor noise and biases drawn from `rng`."""
        self.realism = realism_config(realism)
        self.model.actuator_forcerange[:] = self.rated_forcerange
        self.actuation = None if self.realism.ideal else Actuation(self, self.realism)
        self.state = MeasuredState(self, self.realism, rng)
        self.state.reset()
        if self.actuation is not None:
            self.actuation.reset()

    def _body(self, name: str) -> int:
        bid = int(mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name))
        if bid < 0:
            raise CalfarmError(f"no body named {name!r} in the MuJoCo model")
        return bid

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def reset(self, q: ArrayLike, v: ArrayLike | None = None) -> None:
        """Place the robot at Pinocchio q (and v), targets = q, and compute derived quantities."""
        q = self.robot.check_q(q)
        mujoco.mj_resetData(self.model, self.data)
        self._warnings_seen = (0,) * len(_DIVERGENCE_WARNINGS)
        self.data.qpos[:] = self.conv.q_to_qpos(q, self.model.qpos0)
        if v is not None:
            self.data.qvel[:] = self.conv.v_to_qvel(q, v, self.data.qvel)
        self.data.ctrl[:] = self.conv.q_to_ctrl(q)
        mujoco.mj_forward(self.model, self.data)
        self.restart_state()

    def restart_state(self) -> None:
        """The estimator restarted at the current pose and the command line refilled: after
        `reset` or a scene that moved the robot by hand."""
        self.state.reset()
        if self.actuation is not None:
            self.actuation.reset()

    def q(self) -> NDArray[np.float64]:
        """True configuration, Pinocchio order (quaternion normalised): the simulator's truth."""
        q = self.conv.qpos_to_q(self.data.qpos)
        quat = q[3:7]
        quat /= math.sqrt(quat.dot(quat))  # what np.linalg.norm computes for a vector
        return q

    def v(self) -> NDArray[np.float64]:
        return self.conv.qvel_to_v(self.data.qpos, self.data.qvel)

    def command(self, q_target: ArrayLike, tau_ff: ArrayLike | None = None) -> None:
        """Position-actuator targets from a Pinocchio q, plus optional feed-forward joint torques.

        `tau_ff` (nv,) in Pinocchio order, e.g. `statics.stance_statics(robot, q).tau` restricted
        to the legs, is added to the joints as Go2's low-level command adds its torque term
        (clipped to the URDF effort limits); None leaves the previous feed-forward in place.
        """
        self.data.ctrl[:] = self.conv.q_to_ctrl(self.robot.check_q(q_target))
        if tau_ff is not None:
            ff = np.asarray(tau_ff, dtype=float)
            # finite: one dot product for the per-tick case, the element test if it overflows
            finite = ff.ndim == 1 and (math.isfinite(ff.dot(ff)) or bool(np.all(np.isfinite(ff))))
            if ff.shape != (self.robot.model.nv,) or not finite:
                raise CalfarmError(
                    f"tau_ff must be {self.robot.model.nv} finite joint torques "
                    f"(Pinocchio v order), got shape {ff.shape}"
                )
            limit = self.robot.model.effortLimit  # a copy per read: read once
            tau = np.minimum(np.maximum(ff, -limit), limit)  # np.clip's values
            self.data.qfrc_applied[:] = self.conv.joint_torque_to_qfrc(tau)

    def place(
        self, q_start: ArrayLike, q_hold: ArrayLike | None = None, feedforward: bool = True
    ) -> None:
        """Reset to q_start and hold q_hold (default q_start), legs with the stance feed-forward."""
        q_hold = q_start if q_hold is None else q_hold
        self.reset(q_start)
        self.command(q_hold, self.leg_feedforward(q_hold) if feedforward else None)

    def leg_feedforward(self, q: ArrayLike) -> NDArray[np.float64]:
        """Static stance torques of the 12 leg joints at q (zero elsewhere), Pinocchio order."""
        from calfarm_kin.model.statics import stance_statics

        tau = np.zeros(self.robot.model.nv)
        legs = [self.robot.idx_v(n) for n in self.robot.leg_joint_names()]
        tau[legs] = stance_statics(self.robot, q).tau[legs]
        return tau

    def step(self, n: int = 1, *, check: bool = True) -> None:
        """Advance n physics steps; SimulationError if the state diverged (see `check_state`).

        `check=False` leaves the check to the caller, who then calls `check_state(t0, k)` once
        after its k steps from time t0 (a loop that writes commands between steps): MuJoCo's
        warning counters and the clock add up over the steps, so that one check still sees a
        divergence in any of them; the distance, speed and energy bounds are then checked on
        the last step's state only.
        """
        t0 = self.data.time
        act = self.actuation
        if act is None and self.state.ideal:
            mujoco.mj_step(self.model, self.data, nstep=n)
        else:
            m, d, dt = self.model, self.data, float(self.model.opt.timestep)
            for _ in range(n):
                if act is not None:
                    act.before_step()
                mujoco.mj_step(m, d)
                # the sensors read the step as it ran (the torques: the delayed, limited
                # command), before the controllers' latest command is put back
                self.state.update(dt)
                if act is not None:
                    act.after_step()
        if check:
            self.check_state(t0, n)

    def check_state(self, t0: float | None = None, n: int = 1) -> None:
        """SimulationError naming the time and the body when the last steps diverged.

        Diverged: MuJoCo found a NaN, inf or huge value (it then silently resets the state, so
        its warning counters are what is left to see, and the clock, which the reset set back
        when `t0` says where the n steps started), a non-finite state, a body farther than
        `sim_max_distance_m` from the origin or faster than `sim_max_body_speed_m_s`, or a
        kinetic energy above that speed for the whole robot's mass (design.py).
        """
        m, d = self.model, self.data
        t1 = d.time
        self._check_warnings(t0, n, t1)
        when = f"t = {t1:.4f} s"
        if not math.isfinite(d.qpos.dot(d.qpos) + d.qvel.dot(d.qvel)):
            bad = np.flatnonzero(~np.isfinite(d.qvel))
            body = m.body(int(m.dof_bodyid[bad[0]])).name if len(bad) else "base"
            raise SimulationError(
                f"simulation diverged at {when}: non-finite state at body "
                f"{body!r}{self._bad_inputs()}"
            )
        # cheap screens first (the largest component bounds the norm), the exact test after
        if np.abs(d.xpos).max() > self.sim_config.sim_max_distance_m / _SQRT3:
            far = np.linalg.norm(d.xpos, axis=1)
            b = int(np.argmax(far))
            if far[b] > self.sim_config.sim_max_distance_m:
                raise SimulationError(
                    f"simulation diverged at {when}: body {m.body(b).name!r} "
                    f"is {far[b]:.3g} m from the origin (limit "
                    f"{self.sim_config.sim_max_distance_m} m)"
                )
        if np.abs(d.cvel[:, 3:]).max() > self.sim_config.sim_max_body_speed_m_s / _SQRT3:
            speed = np.linalg.norm(d.cvel[:, 3:], axis=1)
            b = int(np.argmax(speed))
            if speed[b] > self.sim_config.sim_max_body_speed_m_s:
                raise SimulationError(
                    f"simulation diverged at {when}: body {m.body(b).name!r} "
                    f"moves at {speed[b]:.3g} m/s "
                    f"(limit {self.sim_config.sim_max_body_speed_m_s} m/s)"
                )
        mujoco.mj_energyVel(m, d)
        if d.energy[1] > self._max_kinetic_j:
            spin = np.linalg.norm(d.cvel, axis=1) * m.body_mass
            raise SimulationError(
                f"simulation diverged at {when}: kinetic energy "
                f"{d.energy[1]:.3g} J (limit {self._max_kinetic_j:.3g} J), "
                f"largest in body {m.body(int(np.argmax(spin))).name!r}"
            )

    def _check_warnings(self, t0: float | None, n: int, t1: float) -> None:
        """SimulationError when MuJoCo counted a divergence warning, or reset its clock, in the
        n steps from t0 (None: since the last check) to t1."""
        m, d = self.model, self.data
        counts = tuple(d.warning.number[_WARNING_INDEX].tolist())
        prev, self._warnings_seen = self._warnings_seen, counts
        reset = t0 is not None and t1 < t0 + (n - 0.5) * m.opt.timestep
        if counts == prev and not reset:
            return
        grown = [k for k, c0, c1 in zip(_DIVERGENCE_WARNINGS, prev, counts, strict=True) if c1 > c0]
        if not grown and not reset:  # fewer warnings: the data was reset by hand
            return
        if t0 is None:
            when = f"t = {t1:.4f} s"
        else:  # the state was reset: the step that failed started in here
            last = t0 + (n - 1) * m.opt.timestep
            when = f"t = {t0:.4f} s" if n <= 1 else f"t in [{t0:.4f}, {last:.4f}] s"
        if not grown:
            # a reset whose warning was counted before (the reset clears the counters and
            # counts its own warning once): the clock went back all the same
            raise SimulationError(
                f"simulation diverged at {when}: MuJoCo reset the state (its clock went back "
                f"to {t1:.4f} s){self._bad_inputs()}"
            )
        k = grown[0]
        dof = int(d.warning[k].lastinfo)
        body = m.body(int(m.dof_bodyid[dof])).name if 0 <= dof < m.nv else "?"
        raise SimulationError(
            f"simulation diverged at {when}: MuJoCo found a NaN, inf or huge value in "
            f"{_WARNING_NAMES[k]} at DOF {dof} (body {body!r}) and reset the state"
            f"{self._bad_inputs()}"
        )

    def _bad_inputs(self) -> str:
        """'; ctrl of actuator X is nan' when a command or applied force is what went wrong."""
        m, d = self.model, self.data
        bad = np.flatnonzero(~np.isfinite(d.ctrl))
        if len(bad):
            return f"; ctrl of actuator {m.actuator(int(bad[0])).name!r} is {d.ctrl[bad[0]]}"
        bad = np.flatnonzero(~np.isfinite(d.qfrc_applied))
        if len(bad):
            body = m.body(int(m.dof_bodyid[bad[0]])).name
            return f"; qfrc_applied at DOF {bad[0]} (body {body!r}) is {d.qfrc_applied[bad[0]]}"
        return ""

    def pinch_point(self, side: str) -> NDArray[np.float64]:
        p: NDArray[np.float64] = self.data.site_xpos[self.pinch_sites[side]].copy()
        return p

    def base_position(self) -> NDArray[np.float64]:
        p: NDArray[np.float64] = self.data.xpos[self.base_body].copy()
        return p

    def foot_positions(self) -> NDArray[np.float64]:
        """(4, 3) world positions of the FL, FR, RL, RR foot frames."""
        feet: NDArray[np.float64] = self.data.xpos[self.foot_bodies].copy()
        return feet

    def feet_in_contact(self) -> np.ndarray:
        """(4,) bools: does each foot (FL, FR, RL, RR) touch the floor now."""
        return self.contacts()[0]

    def non_foot_contacts(self) -> list[tuple[str, str]]:
        """Body-name pairs of every contact that is not a foot on the floor."""
        return self.contacts()[1]

    def contacts(self) -> tuple[np.ndarray, list[tuple[str, str]]]:
        """(feet touching the floor (4,), body-name pairs of every other contact), one pass."""
        n = self.data.ncon
        if n == 0:
            return np.zeros(len(self.foot_bodies), dtype=bool), []
        foot, body = self._geom_foot, self._geom_body
        touching = [False] * len(self.foot_bodies)
        rest = []
        c = self.data.contact
        for g1, g2 in zip(c.geom1[:n].tolist(), c.geom2[:n].tolist(), strict=True):
            if body[g2] == 0 and foot[g1] >= 0:  # body 0 is the world, which holds the floor
                touching[foot[g1]] = True
            elif body[g1] == 0 and foot[g2] >= 0:
                touching[foot[g2]] = True
            else:
                rest.append((body[g1], body[g2]))
        others = [(self.model.body(a).name, self.model.body(b).name) for a, b in rest]
        return np.array(touching), others
