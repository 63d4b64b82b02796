"""Whole-body planted-stance kinematics: both arms, 12 legs and the free base, four feet fixed.

Built on placo's KinematicsSolver. Each foot is a hard point contact held where the start
configuration has it, the centre of mass stays inside the support polygon of the four feet with a
margin, joint and joint-velocity limits are on, and soft tasks pull the pinch points to their
targets, the base toward level and the joints toward the standing posture. A result whose arm parts
touch the robot or the floor is solved again with placo's collision constraints. Every result is
checked independently with Pinocchio (foot drift, CoM margin, target residuals, joint limits,
collisions) and whatever could not be met is named in `WholeBodyResult.failed`.

placo builds its model without URDF mimic joints, so its q has one entry per finger (29 entries);
`PlacoQMap` is the single place that converts between its q and our Pinocchio q (27 entries) by
joint name. Both use base xyz + quaternion xyzw first.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
import pinocchio as pin
import placo

from calfarm_kin.design import SIDES
from calfarm_kin.errors import CalfarmError
from calfarm_kin.model.robot import Robot, check_side
from calfarm_kin.model.support import FOOT_FRAMES, support_polygon
from calfarm_kin.wholebody.config import (
    _BINDING_COM_M,
    _BINDING_Q,
    _LIMIT_SLACK,
    _PROJECTION_STEPS,
    _WORKING_DRIFT_M,
    WholeBodyConfig,
    WholeBodyResult,
)
from calfarm_kin.wholebody.pair_gate import LazyPairGate, PairGate
from calfarm_kin.wholebody.placo_map import PlacoQMap

__all__ = ["WholeBodySolver", "solve_wholebody"]


class WholeBodySolver:
    """placo whole-body IK with the feet planted, reusable across solves and control steps.

    `solve(targets, q)` iterates to convergence from q; `reset(q)` then `step(targets)` runs one QP
    per control period (velocity limits applied with `config.dt_s`), for tracking.

    Collision pairs are distance-gated (`PairGate`): placo's constraint and the Pinocchio check
    only see the pairs whose bounding spheres are close enough to matter, which changes no answer;
    `gate_pairs = False` hands them every pair (the slow path the tests compare against). placo's
    pairs are gated `gate_extra_m` wider than needed and gated again only once the joint motion
    since could have closed that extra (`LazyPairGate`); `lazy_gate = False` gates every QP.
    """

    gate_pairs: bool = True
    lazy_gate: bool = True
    gate_extra_m: float = 0.01

    def __init__(self, robot: Robot, config: WholeBodyConfig | None = None):
        self.robot = robot
        self.config = (config or WholeBodyConfig()).check()
        urdf_text = robot.urdf_path.read_text()
        # Loading from the package folder with the URDF text resolves package:// meshes; collision
        # meshes stand in for visuals (no COLLADA load) and no collision pairs are built.
        flags = placo.Flags.ignore_collisions | placo.Flags.collision_as_visual
        self.placo_robot = placo.RobotWrapper(str(robot.package_dir), flags, urdf_text)
        self._placo_model = self.placo_robot.model
        self.qmap = PlacoQMap(robot, self._placo_model, urdf_text)
        self._lower = robot.model.lowerPositionLimit.copy()
        self._upper = robot.model.upperPositionLimit.copy()
        self._joint_rows = [
            (robot.model.names[j], robot.model.joints[j].idx_q)
            for j in range(2, robot.model.njoints)
            if robot.model.joints[j].nq == 1
        ]
        self._posture = robot.standing_configuration()
        self._gripper_joints = [n for n in self.placo_robot.model.names if "gripper" in n]
        m = robot.model
        self._slider_speeds = {
            n: float(m.velocityLimit[m.joints[m.getJointId(n)].idx_v])
            for s in SIDES
            for n in robot.arm_joint_names(s)[:1]
        }
        self._data = robot.model.createData()
        self._frame_ids = {f: robot.frame_id(f) for f in FOOT_FRAMES}
        self._frame_ids.update({s: robot.frame_id(robot.pinch_frame_name(s)) for s in SIDES})
        self._pinch_names = {s: robot.pinch_frame_name(s) for s in SIDES}
        self._collisions = None
        self._placo_pairs_ready = False
        self._placo_pairs: list = []  # (placo CollisionPair, geometry name a, b)
        self._placo_gate: PairGate | None = None
        self._placo_lazy: LazyPairGate | None = None
        self._gated: tuple | None = None  # (allowed mask, near mask) placo's pairs were made from
        self._pair_allowed = np.zeros(0, bool)  # of _placo_pairs: the retry's parts filter
        self._active_pairs: bytes | None = None  # the pairs placo's collision model holds now
        self._check_gate: PairGate | None = None  # over the Pinocchio checker's pairs
        self._moving_rows: dict = {}  # (targeted sides, hold flag) -> the rows that can bind
        self._avoiding = False
        self._kin = None
        self._drift = None
        self.reset(robot.standing_configuration())

    # -- state ------------------------------------------------------------------------------

    @property
    def q(self) -> np.ndarray:
        """Current configuration (Pinocchio order)."""
        return self.qmap.to_pinocchio(self.placo_robot.state.q)

    def reset(self, q) -> None:
        """Start from q: the four feet are held where q has them, the polygon is theirs."""
        q = self._check_start(q)
        self._q_start = q.copy()
        self.placo_robot.state.q = self.qmap.to_placo(q)
        self.placo_robot.update_kinematics()
        self._drift = None
        self._feet = {f: self.robot.frame_position(q, f) for f in FOOT_FRAMES}
        self._polygon = support_polygon(self.robot, q)
        # the polygon's edges for the CoM margin (com_margin_m's formula, once per reset)
        poly = np.asarray(self._polygon, float)
        x, y = poly[:, 0], poly[:, 1]
        if np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) < 0:
            poly = poly[::-1]
        edge = np.roll(poly, -1, axis=0) - poly
        self._edge_a = poly
        self._edge_n = (
            np.stack([-edge[:, 1], edge[:, 0]], 1) / np.linalg.norm(edge, axis=1)[:, None]
        )
        self._edges = [
            (*map(float, n), *map(float, a)) for n, a in zip(self._edge_n, poly, strict=True)
        ]
        yaw = _yaw(pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix())
        self._base_rotation = pin.rpy.rpyToMatrix(0.0, 0.0, yaw)
        self._kin = None

    def _check_start(self, q) -> np.ndarray:
        q = self.robot.check_q(q).copy()
        q[3:7] /= np.linalg.norm(q[3:7])
        below = q[7:] < self._lower[7:] - _LIMIT_SLACK
        above = q[7:] > self._upper[7:] + _LIMIT_SLACK
        if below.any() or above.any():
            bad = [name for name, k in self._joint_rows if below[k - 7] or above[k - 7]]
            raise CalfarmError(
                f"start configuration is outside the joint limits at {bad}; the "
                f"whole-body solver starts from a configuration within limits"
            )
        return np.clip(
            q,
            np.r_[np.full(7, -np.inf), self._lower[7:]],
            np.r_[np.full(7, np.inf), self._upper[7:]],
        )

    # -- problem construction ---------------------------------------------------------------

    def _build(
        self,
        sides: tuple[str, ...],
        scale: float = 1.0,
        relax: str | None = None,
        contacts_only: bool = False,
        base_pose: np.ndarray | None = None,
        avoid_collisions: bool = False,
        dt_scale: float = 1.0,
    ):
        """A placo KinematicsSolver with this problem's tasks; `relax` drops one hard group.

        `contacts_only` keeps the feet, CoM, limits and a regulariser and nothing else: its steps
        project a configuration back onto the planted-feet set. `base_pose` (4x4, world) replaces
        the level-base orientation task by a soft frame task on the trunk (body pose command).
        """
        c = self.config
        solver = placo.KinematicsSolver(self.placo_robot)
        solver.enable_joint_limits(c.joint_limits and relax != "joint_limits")
        solver.enable_velocity_limits(c.velocity_limits and relax != "velocity_limits")
        solver.dt = c.dt_s * dt_scale
        tasks = {}
        foot_priority = "soft" if relax == "feet" else c.foot_priority
        for f, p in self._feet.items():
            t = solver.add_position_task(f, p)
            t.configure(f"foot:{f}", foot_priority, 1e3)
            tasks[f] = t
        # placo wants the polygon clockwise; ours is counter-clockwise
        com = solver.add_com_polygon_constraint(
            [np.asarray(v) for v in self._polygon[::-1]], c.com_margin_m
        )
        com.configure("com_polygon", "soft" if relax == "com_polygon" else c.com_priority, 1e3)
        keep = [tasks, com]
        if avoid_collisions:
            self._prepare_collision_pairs()
            avoid = solver.add_avoid_self_collisions_constraint()
            avoid.self_collisions_margin = c.collision_margin_m
            avoid.self_collisions_trigger = c.collision_trigger_m
            avoid.configure("collisions", "hard", 1.0)
            keep.append(avoid)
        if not contacts_only:
            if base_pose is None:
                base = solver.add_orientation_task("base", self._base_rotation)
                base.configure("base_orientation", "soft", c.base_orientation_weight * scale)
            else:
                base = solver.add_frame_task("base", base_pose)
                base.configure("base_pose", "soft", c.base_pose_weight, c.base_pose_weight)
            posture = solver.add_joints_task()
            for name in self.robot.leg_joint_names() + [
                n for s in SIDES for n in self.robot.arm_joint_names(s)
            ]:
                posture.set_joint(name, float(self._posture[self.robot.idx_q(name)]))
            posture.configure("posture", "soft", c.posture_weight * scale)
            keep += [base, posture]
            if c.com_centering_weight > 0:
                centre = np.r_[self._polygon.mean(axis=0), 0.0]
                centring = solver.add_com_task(centre)
                centring.mask.set_axises("xy")
                centring.configure("com_centering", "soft", c.com_centering_weight * scale)
                keep.append(centring)
        solver.add_regularization_task(c.regularization_weight)
        for name in self._gripper_joints:
            solver.mask_dof(name)
        if c.hold_untargeted_arms:
            for side in SIDES:
                if side not in sides:
                    for name in self.robot.arm_joint_names(side):
                        solver.mask_dof(name)
        target_tasks = {}
        for side in sides:
            t = solver.add_position_task(self.robot.pinch_frame_name(side), np.zeros(3))
            t.configure(f"target:{side}", "soft", c.target_weight)
            target_tasks[side] = t
        # placo's tasks and constraints live as long as the solver holds them; keep references
        return {
            "solver": solver,
            "targets": target_tasks,
            "keep": keep,
            "sides": sides,
            "scale": scale,
            "avoid": avoid_collisions,
        }

    # -- iterations -------------------------------------------------------------------------

    def _iterate(self, kin, targets) -> tuple[float, float]:
        """One QP step with backtracking on the contacts; returns (step norm taken, qp seconds).

        The QP keeps the feet fixed only to first order (the next step corrects the rest); near a
        singular leg (knee at its stop) a full step can slide a foot far, so the step is halved
        until the drift stays under `_WORKING_DRIFT_M`. `_project` removes what is left at the end.
        A step that cannot be made safe is not taken (norm 0).
        """
        for side, t in kin["targets"].items():
            t.target_world = targets[side]
        state = self.placo_robot.state
        q0 = np.array(state.q)
        allowed = max(self._current_drift(), _WORKING_DRIFT_M)
        if kin["avoid"]:
            self._gate_pairs(q0)
        t0 = time.perf_counter()
        dq = kin["solver"].solve(False)
        qp_s = time.perf_counter() - t0
        model = self._placo_model
        # start from twice the last accepted fraction: a step that had to be halved k times is
        # likely to need it again, and each try costs a kinematics update
        alpha = min(1.0, 2.0 * kin.get("alpha", 1.0))
        for _ in range(16):
            state.q = pin.integrate(model, q0, alpha * dq)
            self.placo_robot.update_kinematics()
            drift = self._placo_foot_drift()
            if drift <= allowed:
                kin["alpha"] = alpha
                self._drift = drift
                return float(alpha * math.sqrt(dq.dot(dq))), qp_s  # np.linalg.norm's sum
            alpha *= 0.5
        state.q = q0
        self.placo_robot.update_kinematics()
        return 0.0, qp_s

    def _current_drift(self) -> float:
        """Foot drift of placo's current state (kept from the last accepted step)."""
        if self._drift is None:
            self._drift = self._placo_foot_drift()
        return self._drift

    def _project(self, kin=None, steps: int = _PROJECTION_STEPS) -> tuple[str | None, float]:
        """Newton steps on the contacts alone until the foot drift is far below the tolerance."""
        qp_total = 0.0
        for _ in range(steps):
            if self._current_drift() < 1e-3 * self.config.foot_drift_tolerance_m:
                break
            kin = kin or self._build((), contacts_only=True)
            try:
                norm, qp_s = self._iterate(kin, {})
            except RuntimeError as exc:
                return str(exc), qp_total
            qp_total += qp_s
            if norm == 0.0:
                break
        return None, qp_total

    def _placo_residual(self, targets) -> float:
        """Worst distance between a pinch point and its target in placo's current state."""
        get = self.placo_robot.get_T_world_frame
        worst = 0.0
        for side, p in targets.items():
            d = get(self._pinch_names[side])[:3, 3] - p
            worst = max(worst, float(d.dot(d)))
        return math.sqrt(worst)

    def _placo_foot_drift(self) -> float:
        """Largest distance of a foot frame from where the solve started, in placo's state."""
        get, worst = self.placo_robot.get_T_world_frame, 0.0
        for f, p in self._feet.items():
            d = get(f)[:3, 3] - p
            worst = max(worst, d.dot(d))
        return math.sqrt(worst)

    def step(self, targets: dict, *, check: bool = False) -> WholeBodyResult:
        """One control step toward `targets` from the current state (call `reset(q)` first).

        Incremental: the result reports this step's progress (residual so far, how much closer),
        and its `success` is True only once the targets are within tolerance.

        The task step gets 90 % of each joint's velocity budget for the period `dt_s`, and a
        contact projection (up to 3 Newton steps on the feet alone) the remaining 10 %, so the
        feet stay put to well under the tolerance while no joint exceeds its velocity limit.
        Collision constraints are on unless `collision_avoidance="off"` (a step cannot retry).

        Every step is re-checked with Pinocchio (foot drift, CoM margin, residuals, limits); the
        exact collision test of every arm pair, which costs more than the step, runs when
        `check=True`, or on the answer kept with `check(targets)`.
        """
        t0 = time.perf_counter()
        targets = self._check_targets(targets)
        sides = tuple(s for s in SIDES if s in targets)
        get = self.placo_robot.get_T_world_frame
        before = {}
        for side, p in targets.items():
            d = get(self._pinch_names[side])[:3, 3] - p
            before[side] = math.sqrt(d.dot(d))  # np.linalg.norm's sum
        if self._kin is None or self._kin["sides"] != sides or self._kin["scale"] != 1.0:
            self._avoiding = self.config.collision_avoidance != "off"
            self._kin = self._build(sides, avoid_collisions=self._avoiding, dt_scale=0.9)
            self._kin_projection = self._build((), contacts_only=True, dt_scale=0.1 / 3)
        qp_error = None
        qp_s = 0.0
        try:
            norm, qp_s = self._iterate(self._kin, targets)
        except RuntimeError as exc:
            qp_error, norm = str(exc), np.inf
        if qp_error is None:
            qp_error, proj_s = self._project(self._kin_projection, steps=3)
            qp_s += proj_s
        res = self._result(
            targets, 1, norm < self.config.step_tolerance, qp_error, 0.0, qp_s, sides, check
        )
        res.incremental, res.start_residuals_m = True, before
        res.solve_time_s = time.perf_counter() - t0  # the checks included
        return res

    def check(self, targets: dict | None = None) -> WholeBodyResult:
        """The full Pinocchio re-check of the current state (a tracking answer one keeps):
        foot drift, CoM margin, limits, residuals to `targets` and collisions of every pair."""
        t0 = time.perf_counter()
        targets = self._check_targets({} if targets is None else targets)
        sides = tuple(s for s in SIDES if s in targets)
        res = self._result(targets, 0, True, None, 0.0, 0.0, sides)
        res.solve_time_s = time.perf_counter() - t0
        return res

    def solve(self, targets: dict, q=None, base_pose=None) -> WholeBodyResult:
        """Iterate from q (default: the current state) until the step vanishes or max_iterations.

        Two phases: first with the full posture and base-orientation weights (they choose the
        body pose), then with them scaled by `refine_scale` so reachable targets are met exactly.
        `base_pose` (4x4 world pose of the trunk) optionally commands the body pose softly.
        With `collision_avoidance="retry"` a colliding result is solved again from q with placo's
        collision constraints on (arm parts vs robot and floor).
        """
        t0 = time.perf_counter()
        targets = self._check_targets(targets)
        base_pose = _check_pose(base_pose)
        q_start = self.q if q is None else self._check_start(q)
        # the warm start serves the first attempt; collision retries start from q itself (the
        # arm-only answer may be the pose that touched)
        q_first = self._warm_start(targets, q_start) if self.config.warm_start else q_start
        mode = self.config.collision_avoidance
        self._set_slider_limits(self.config.slider_step_m / self.config.dt_s)
        try:
            result = self._solve_once(
                targets,
                q_start if mode == "always" else q_first,
                base_pose,
                avoid=(mode == "always"),
            )
            if mode == "retry" and "collision" in result.failed:
                # collisions only where needed: first with the pairs of the parts that touched,
                # then, if something else touches, with every pair
                first = result
                parts = {n for pair in self._colliding_pairs(result.q) for n in pair}
                q_retry = (
                    q_first
                    if q_first is not q_start and not self._colliding_pairs(q_first)
                    else q_start
                )  # the warm start again when it touches nothing
                result = self._solve_once(targets, q_retry, base_pose, avoid=True, parts=parts)
                if result.failed:  # not good enough: every pair, from q itself
                    again = result
                    result = self._solve_once(targets, q_start, base_pose, avoid=True)
                    result.iterations += again.iterations
                    result.qp_time_s += again.qp_time_s
                result.iterations += first.iterations
                result.qp_time_s += first.qp_time_s
                result.collision_retry = True
        finally:
            self._set_slider_limits(None)
        result.solve_time_s = time.perf_counter() - t0
        return result

    def _warm_start(self, targets, q) -> np.ndarray:
        """q with each targeted arm at the arm-only DLS answer (within limits, legs and base
        as in q): the whole-body iterations then only add what the arm cannot do alone."""
        from calfarm_kin.ik.analytic import solve_analytic
        from calfarm_kin.ik.dls import solve_dls

        for side, p in targets.items():
            arm = q[self.robot.arm_q_indices(side)]
            sols = solve_analytic(self.robot, p, side, q)  # exact when the arm reaches alone
            if sols:
                q = min(sols, key=lambda r: float(np.sum((r.arm_q - arm) ** 2))).q
            else:  # out of the arm's reach: towards it, from where the arm is
                q = solve_dls(self.robot, p, side, q, mode="track", max_iterations=30).q
        return q

    def _set_slider_limits(self, speed_m_s: float | None) -> None:
        """Slider velocity limits in placo: at least `speed_m_s` (offline solve), or the model's."""
        for name, v in self._slider_speeds.items():
            self.placo_robot.set_velocity_limit(name, v if speed_m_s is None else max(v, speed_m_s))

    def _solve_once(
        self, targets, q_start, base_pose, avoid: bool, parts: set[str] | None = None
    ) -> WholeBodyResult:
        self.reset(q_start)
        if avoid:
            self._prepare_collision_pairs()
            self._use_pairs(parts)
        self._avoiding = avoid
        sides = tuple(s for s in SIDES if s in targets)
        c = self.config
        qp_error, it, converged, qp_total = None, 0, False, 0.0
        phase_budget = (max(1, c.max_iterations * 3 // 4), c.max_iterations)
        for phase, scale in enumerate((1.0, c.refine_scale)):
            kin = self._build(sides, scale=scale, base_pose=base_pose, avoid_collisions=avoid)
            converged = False
            history: list[float] = []
            while it < phase_budget[phase]:
                try:
                    norm, qp_s = self._iterate(kin, targets)
                except RuntimeError as exc:
                    qp_error = str(exc)
                    break
                qp_total += qp_s
                it += 1
                if norm < c.step_tolerance:
                    converged = True
                    break
                if not targets:
                    continue
                history.append(self._placo_residual(targets))
                if phase == 0:
                    k = c.stall_iterations
                    if (len(history) > k and history[-1 - k] - history[-1] < c.stall_m) or (
                        history[-1] <= 0.1 * c.target_tolerance_m and norm < c.settled_step
                    ):
                        break  # the body pose is chosen: refine from here
                elif (
                    len(history) > 2
                    and norm < c.settled_step
                    and abs(history[-3] - history[-1]) < c.settled_m
                ):
                    converged = True
                    break
            if qp_error is not None:
                break
        # the feet go back where they were even after an infeasible QP (the failure is reported)
        proj_error, qp_s = self._project()
        qp_total += qp_s
        qp_error = qp_error or proj_error
        self._kin = None
        result = self._result(targets, it, converged, qp_error, 0.0, qp_total, sides)
        if avoid and parts is not None:
            self._use_pairs(None)
        return result

    # -- checks and the report --------------------------------------------------------------

    def _check_targets(self, targets) -> dict[str, np.ndarray]:
        if not isinstance(targets, dict):
            raise CalfarmError(
                f"targets must be a dict {{side: xyz}} with sides in {list(SIDES)}, "
                f"got {type(targets).__name__}"
            )
        out = {}
        for side, xyz in targets.items():
            if side not in SIDES:
                check_side(side)  # raises, naming the sides
            p = np.asarray(xyz, dtype=float)
            if p.shape != (3,) or not np.isfinite(p).all():
                raise CalfarmError(
                    f"target for {side!r} must be a finite (3,) world point in metres, got {xyz!r}"
                )
            out[side] = p
        return out

    def _result(  # noqa: C901
        self, targets, iterations, converged, qp_error, solve_s, qp_s, sides, collisions=True
    ):
        """The Pinocchio re-check of placo's current state; `collisions=False` leaves out the
        collision test and the collision entries of `binding` (a tracking step's light check)."""
        c, robot = self.config, self.robot
        failed: dict[str, str] = {}
        q = self.q
        lo, hi = self._lower[7:], self._upper[7:]
        excess = np.maximum(lo - q[7:], q[7:] - hi)
        worst = excess.max()
        if worst > 1e-6:
            for name, k in self._joint_rows:
                if excess[k - 7] > 1e-6:
                    failed[f"joint_limits:{name}"] = (
                        f"solver left {name} {excess[k - 7]:.2e} outside its limits; clipped back"
                    )
        if worst > 0:  # else within the limits: clipping changes nothing
            q[7:] = np.clip(q[7:], lo, hi)
        if failed:  # the clipped q is what we return; resync placo so tracking continues from it
            self.placo_robot.state.q = self.qmap.to_placo(q)
            self.placo_robot.update_kinematics()
            self._drift = None

        binding = self._binding_joints(q, sides)
        if self._avoiding and collisions:
            self._gate_pairs()
            names = self._placo_geometry_names
            for d in self.placo_robot.distances():
                if d.min_distance < c.collision_margin_m + 5e-4:
                    binding.append(
                        f"collision {names[d.objA]}|{names[d.objB]} ({d.min_distance * 1e3:.1f} mm)"
                    )
        data, model, ids, place = self._data, robot.model, self._frame_ids, pin.updateFramePlacement
        pin.forwardKinematics(model, data, q)
        drift, residuals = {}, {}
        for out, points in ((drift, self._feet), (residuals, targets)):
            for name, p in points.items():
                d = place(model, data, ids[name]).translation - p
                out[name] = math.sqrt(d.dot(d))
        com = pin.centerOfMass(model, data, False)  # on the kinematics above
        cx, cy = float(com[0]), float(com[1])
        margin = min(nx * (cx - ax) + ny * (cy - ay) for nx, ny, ax, ay in self._edges)
        if margin - c.com_margin_m < _BINDING_COM_M:
            binding.append(f"com_polygon (margin {margin * 1e3:.1f} mm)")

        for f, d in drift.items():
            if d > c.foot_drift_tolerance_m:
                failed[f"foot:{f}"] = (
                    f"moved {d:.2e} m (tolerance {c.foot_drift_tolerance_m:.0e} m)"
                )
        if margin < c.com_margin_m - 1e-6:
            failed["com_polygon"] = (
                f"CoM margin {margin * 1e3:.1f} mm inside the support "
                f"polygon, required {c.com_margin_m * 1e3:.1f} mm"
            )
        why_binding = ", ".join(binding) if binding else "none (out of reach or a local minimum)"
        for side, r in residuals.items():
            if r > c.target_tolerance_m:
                failed[f"target:{side}"] = (
                    f"pinch point stays {r * 1e3:.1f} mm from the target "
                    f"(tolerance {c.target_tolerance_m * 1e3:.1f} mm); "
                    f"binding at the best pose: {why_binding}"
                )
        if c.check_collisions and collisions:
            pairs = self._colliding_pairs(q, kinematics_done=True)
            if pairs:
                failed["collision"] = (
                    "arm parts in contact with the robot or the floor: "
                    + ", ".join(f"{a}|{b}" for a, b in pairs)
                )
        if qp_error is not None:
            culprits = self._diagnose(targets)
            failed["qp"] = f"placo reported an infeasible QP ({qp_error.strip()}); " + (
                f"it becomes feasible when relaxing: {', '.join(culprits)}"
                if culprits
                else "no single relaxed constraint makes it feasible"
            )
        return WholeBodyResult(
            q=q,
            success=not failed,
            iterations=iterations,
            converged=converged,
            targets=dict(targets),
            target_residuals_m=residuals,
            foot_drift_m=drift,
            com_margin_m=margin,
            required_com_margin_m=c.com_margin_m,
            failed=failed,
            binding=binding,
            solve_time_s=solve_s,
            qp_time_s=qp_s,
            collisions_checked=bool(collisions and c.check_collisions),
        )

    def _binding_joints(self, q, sides) -> list[str]:
        """The moving joints within `_BINDING_Q` of a limit, named as the report names them."""
        key = (sides, self.config.hold_untargeted_arms)
        rows = self._moving_rows.get(key)
        if rows is None:
            held = set(self._gripper_joints)  # joints the solver never moves cannot bind
            if self.config.hold_untargeted_arms:
                held.update(
                    n for s in SIDES if s not in sides for n in self.robot.arm_joint_names(s)
                )
            rows = [(n, k) for n, k in self._joint_rows if n not in held]
            idx = np.array([k for _, k in rows], dtype=int)
            rows = ([n for n, _ in rows], idx, self._lower[idx], self._upper[idx])
            self._moving_rows[key] = rows
        names, idx, lower, upper = rows
        qm = q[idx]
        near_lo = qm - lower < _BINDING_Q
        near = np.flatnonzero(near_lo | (upper - qm < _BINDING_Q))
        return [
            f"{names[j]} at lower limit" if near_lo[j] else f"{names[j]} at upper limit"
            for j in near.tolist()
        ]

    def _prepare_collision_pairs(self) -> None:
        """Give placo's collision model the pairs our checker uses (arm parts vs robot and floor).

        Meshes become their convex hulls (GJK distances, ~20x faster than on the triangle
        meshes; Go2's collision meshes are convex already) and a floor half-space is added.
        """
        if self._placo_pairs_ready:
            return
        import coal

        from calfarm_kin.model.collision import FLOOR_NAME

        cm = self.placo_robot.collision_model
        for i in range(cm.ngeoms):
            g = cm.geometryObjects[i]
            if isinstance(g.geometry, coal.BVHModelBase):
                g.geometry.buildConvexHull(True, "Qt")
                g.geometry = g.geometry.convex
        cm.addGeometryObject(
            pin.GeometryObject(
                FLOOR_NAME, 0, 0, pin.SE3.Identity(), coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
            )
        )
        index = {cm.geometryObjects[i].name: i for i in range(cm.ngeoms)}
        self._placo_geometry_names = list(index)
        for a, b in self._checker().pair_names:
            # the front arms cannot reach the rear legs (> 0.35 m behind the front knees); the
            # result is still checked against every pair
            if not b.startswith(("RL_", "RR_")):
                self._placo_pairs.append((pin.CollisionPair(index[a], index[b]), a, b))
        self._placo_gate = PairGate(
            self._placo_model, cm, [(p.first, p.second) for p, _, _ in self._placo_pairs]
        )
        self._placo_lazy = LazyPairGate(self._placo_gate, self.gate_extra_m)
        self._placo_pairs_ready = True
        self._use_pairs(None)

    def _use_pairs(self, parts: set[str] | None) -> None:
        """placo's collision pairs: those with a geometry in `parts`, or all (None)."""
        self._pair_allowed = np.array(
            [parts is None or a in parts or b in parts for _, a, b in self._placo_pairs], bool
        )
        self._active_pairs = None
        self._gate_pairs()

    def _gate_pairs(self, q_placo: np.ndarray | None = None) -> None:
        """Give placo's collision model the allowed pairs that may be within the constraint's
        trigger (or the binding report's distance) at placo's current state (`q_placo`).

        placo's constraint takes only pairs closer than the trigger, so the pairs left out
        change nothing but the distances placo no longer computes; pairs kept beyond it (the
        lazy gate's extra) change nothing either.
        """
        keep = self._pair_allowed
        if self.gate_pairs:
            c, gate, get = self.config, self._placo_gate, self.placo_robot.get_T_world_frame
            reach = max(c.collision_trigger_m, c.collision_margin_m + 5e-4)

            def poses():
                return np.array([get(f) for f in gate.frames])

            if self.lazy_gate:
                q = np.array(self.placo_robot.state.q) if q_placo is None else q_placo
                near = self._placo_lazy.near(q, poses, reach)
                if self._gated is not None and self._gated[0] is keep and self._gated[1] is near:
                    return  # the same masks as the pairs placo holds
                self._gated = (keep, near)
            else:
                near, self._gated = gate.lower_bounds(poses()) < reach + 1e-6, None
            keep = keep & near
        else:
            self._gated = None
        key = np.packbits(keep).tobytes()
        if key == self._active_pairs:
            return
        cm = self.placo_robot.collision_model
        cm.removeAllCollisionPairs()
        for k in np.flatnonzero(keep):
            cm.addCollisionPair(self._placo_pairs[k][0])
        self._active_pairs = key

    def _checker(self):
        """The robot's arm collision checker, built once per solver."""
        if self._collisions is None:
            from calfarm_kin.model.collision import CollisionChecker

            self._collisions = CollisionChecker(self.robot)
        return self._collisions

    def _colliding_pairs(self, q, kinematics_done: bool = False) -> list[tuple[str, str]]:
        """The checker's touching pairs at q (Pinocchio, exact): only the pairs whose bounding
        spheres overlap are tested, the same answer as `CollisionChecker.colliding_pairs`.

        `kinematics_done`: `self._data` holds the forward kinematics of q already.
        """
        checker = self._checker()
        if not self.gate_pairs:
            return list(checker.colliding_pairs(q))
        model, data = self.robot.model, self._data
        if self._check_gate is None:
            gm = checker.geometry_model
            pairs = [(p.first, p.second) for p in gm.collisionPairs]
            self._check_gate = PairGate(model, gm, pairs)
            self._check_joints = [model.getJointId(n) for n in self._check_gate.frames]
            self._check_data = pin.GeometryData(gm)
        if not kinematics_done:
            pin.forwardKinematics(model, data, q)
        poses = np.array([data.oMi[j].homogeneous for j in self._check_joints])
        near = self._check_gate.candidates(poses, 0.0)
        if len(near) == 0:
            return []
        gm, gd = checker.geometry_model, self._check_data
        pin.updateGeometryPlacements(model, data, gm, gd)
        return [checker.pair_names[k] for k in near if pin.computeCollision(gm, gd, int(k))]

    def _diagnose(self, targets) -> list[str]:
        """Names of the hard groups whose relaxation alone makes the current QP feasible."""
        culprits = []
        sides = tuple(s for s in SIDES if s in targets)
        groups = ["com_polygon", "feet", "joint_limits", "velocity_limits"]
        if self._avoiding:
            groups.append("collisions")
            self._gate_pairs()
        for group in groups:
            kin = self._build(
                sides, relax=group, avoid_collisions=self._avoiding and group != "collisions"
            )
            for side, t in kin["targets"].items():
                t.target_world = targets[side]
            try:
                kin["solver"].solve(False)
            except RuntimeError:
                continue
            culprits.append(group)
        return culprits


def _check_pose(pose):
    if pose is None:
        return None
    T = np.asarray(pose, dtype=float)
    if (
        T.shape != (4, 4)
        or not np.all(np.isfinite(T))
        or not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6)
    ):
        raise CalfarmError(
            "base_pose must be a finite 4x4 homogeneous transform with a rotation "
            "block (world pose of the trunk)"
        )
    return T


def _yaw(rotation: np.ndarray) -> float:
    return float(math.atan2(rotation[1, 0], rotation[0, 0]))


def solve_wholebody(
    robot: Robot,
    targets: dict,
    q=None,
    config: WholeBodyConfig | None = None,
    solver: WholeBodySolver | None = None,
    **overrides,
) -> WholeBodyResult:
    """Whole-body pinch-point IK with the feet planted, from q (default: the standing stance).

    `targets` maps "left"/"right" to world points [m]; keyword overrides set WholeBodyConfig
    fields (e.g. `com_margin_m=0.03`). Pass a `solver` to reuse its placo model across calls.
    """
    if solver is None:
        cfg = replace(config or WholeBodyConfig(), **overrides).check()
        return WholeBodySolver(robot, cfg).solve(
            targets, robot.standing_configuration() if q is None else q
        )
    if solver.robot is not robot:
        raise CalfarmError("solver was built for a different Robot than the one passed")
    saved = solver.config
    solver.config = replace(config or saved, **overrides).check()
    try:
        return solver.solve(targets, robot.standing_configuration() if q is None else q)
    finally:
        solver.config = saved
