"""Whole-body planted-stance solver: q conversion, feet, CoM, limits, poses, failure report."""

import numpy as np
import pinocchio as pin
import pytest

from calfarm_kin.design import SIDES
from calfarm_kin.wholebody import (
    FOOT_FRAMES,
    WholeBodyConfig,
    WholeBodySolver,
    com_margin_m,
    cooperative_lift_targets,
    handover_targets,
    solve_wholebody,
    support_polygon,
)


@pytest.fixture(scope="module")
def solver(robot):
    return WholeBodySolver(robot)


def _random_q(robot, rng):
    m = robot.model
    q = pin.randomConfiguration(
        m, np.r_[-np.ones(7), m.lowerPositionLimit[7:]], np.r_[np.ones(7), m.upperPositionLimit[7:]]
    )
    return q


def _feet(robot, q):
    return {f: robot.frame_position(q, f) for f in FOOT_FRAMES}


def _rectangle_margin(robot, q_stand, xy):
    """CoM margin for the standing stance's feet, which form an axis-aligned rectangle."""
    feet = np.array([robot.frame_position(q_stand, f)[:2] for f in FOOT_FRAMES])
    x_lo, x_hi = feet[:, 0].min(), feet[:, 0].max()
    y_lo, y_hi = feet[:, 1].min(), feet[:, 1].max()
    return min(x_hi - xy[0], xy[0] - x_lo, y_hi - xy[1], xy[1] - y_lo)


def _within_limits(robot, q):
    lo, hi = robot.model.lowerPositionLimit[7:], robot.model.upperPositionLimit[7:]
    return bool(np.all(q[7:] >= lo) and np.all(q[7:] <= hi))


def _check_planted(robot, res, q_start, margin):
    """Independent checks of a result: feet where they started, CoM, limits, residuals."""
    before, after = _feet(robot, q_start), _feet(robot, res.q)
    for f in FOOT_FRAMES:
        assert np.linalg.norm(after[f] - before[f]) < 1e-6, f
    com = pin.centerOfMass(robot.model, robot.model.createData(), res.q)
    assert _rectangle_margin(robot, q_start, com[:2]) >= margin - 1e-6
    assert _within_limits(robot, res.q)
    assert abs(np.linalg.norm(res.q[3:7]) - 1.0) < 1e-12
    for side, p in res.targets.items():
        assert np.isclose(
            np.linalg.norm(robot.pinch_point(res.q, side) - p),
            res.target_residuals_m[side],
            atol=1e-12,
        )


# -- conversion between placo's q and ours -------------------------------------------------------


def test_placo_q_map_matches_pinocchio_kinematics(robot, solver):
    rng = np.random.default_rng(3)
    data = robot.model.createData()
    pr = solver.placo_robot
    for _ in range(20):
        q = _random_q(robot, rng)
        q = robot.with_gripper_opening(q, "left", rng.uniform(0, 0.04))
        qp = solver.qmap.to_placo(q)
        assert qp.shape == (pr.model.nq,) and pr.model.nq == robot.model.nq + 2
        assert np.allclose(solver.qmap.to_pinocchio(qp), q, atol=1e-15)
        pr.state.q = qp
        pr.update_kinematics()
        pin.framesForwardKinematics(robot.model, data, q)
        for name in ("base", "FL_pinch", "FR_pinch", "FL_finger_b", "FR_finger_b") + FOOT_FRAMES:
            T = pr.get_T_world_frame(name)
            M = data.oMf[robot.frame_id(name)]
            assert np.allclose(T[:3, 3], M.translation, atol=1e-12), name
            assert np.allclose(T[:3, :3], M.rotation, atol=1e-12), name
        assert np.allclose(pr.com_world(), pin.centerOfMass(robot.model, data, q), atol=1e-12)
    solver.reset(robot.standing_configuration())


def test_com_margin_against_rectangle_formula(robot, q_stand):
    poly = support_polygon(robot, q_stand)
    rng = np.random.default_rng(0)
    for xy in rng.uniform([-0.3, -0.25], [0.3, 0.25], size=(200, 2)):
        inside = _rectangle_margin(robot, q_stand, xy)
        got = com_margin_m(poly, xy)
        if inside >= 0:
            assert np.isclose(got, inside, atol=1e-12)
        else:
            assert got < 0


# -- solving -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "side, offset",
    [
        ("left", (0.05, 0.0, -0.05)),
        ("left", (0.10, 0.0, -0.09)),
        ("right", (0.0, 0.0, 0.15)),
        ("right", (0.0, 0.2, 0.0)),
        ("left", (0.0, -0.2, 0.0)),
    ],
)
def test_reachable_target_met_with_feet_planted(robot, q_stand, solver, side, offset):
    target = robot.pinch_point(q_stand, side) + np.array(offset)
    res = solve_wholebody(robot, {side: target}, solver=solver)
    assert res.success, res.report()
    assert res.target_residuals_m[side] < 1e-3
    _check_planted(robot, res, q_stand, solver.config.com_margin_m)


def test_untargeted_arm_holds_its_joints(robot, q_stand, solver):
    q = q_stand.copy()
    q[robot.arm_q_indices("right")] = [0.03, -0.4, 0.5]
    target = robot.pinch_point(q, "left") + np.array([0.08, 0.0, -0.10])
    res = solve_wholebody(robot, {"left": target}, q, solver=solver)
    assert res.success, res.report()
    assert np.array_equal(res.q[robot.arm_q_indices("right")], q[robot.arm_q_indices("right")])
    assert not np.allclose(res.q[robot.arm_q_indices("left")], q[robot.arm_q_indices("left")])


def _arm_only_distance(robot, q_stand, side, target, n=16):
    """Distance from target to the nearest pinch point of an n^3 joint grid with the body still."""
    lo, hi = robot.arm_limits(side)
    data = robot.model.createData()
    fid = robot.frame_id(robot.pinch_frame_name(side))
    q = q_stand.copy()
    best = np.inf
    for a in np.linspace(lo[0], hi[0], n):
        for b in np.linspace(lo[1], hi[1], n):
            for c in np.linspace(lo[2], hi[2], n):
                q[robot.arm_q_indices(side)] = [a, b, c]
                pin.forwardKinematics(robot.model, data, q)
                p = pin.updateFramePlacement(robot.model, data, fid).translation
                best = min(best, float(np.linalg.norm(p - target)))
    return best


def test_body_helps_reach_beyond_the_arm(robot, q_stand, solver):
    """A low point further ahead than the arm reaches is met by moving the trunk."""
    q = q_stand.copy()
    lo, hi = robot.arm_limits("left")
    q[robot.arm_q_indices("left")] = [hi[0], hi[1], 0.0]  # slider out, pitched fully down
    target = robot.pinch_point(q, "left") + np.array([0.06, 0.0, 0.01])
    assert _arm_only_distance(robot, q_stand, "left", target) > 0.02
    res = solve_wholebody(robot, {"left": target}, q_stand, solver=solver)
    assert res.success, res.report()
    assert np.linalg.norm(res.q[:3] - q_stand[:3]) > 0.02  # the base moved
    _check_planted(robot, res, q_stand, solver.config.com_margin_m)


def test_com_constraint_holds_and_binds(robot, q_stand, solver):
    """Far forward: the trunk leans until the CoM margin binds; a smaller margin reaches further."""
    target = robot.pinch_point(q_stand, "left") + np.array([0.25, -0.05, -0.05])
    strict = solve_wholebody(robot, {"left": target}, solver=solver, com_margin_m=0.10)
    loose = solve_wholebody(robot, {"left": target}, solver=solver, com_margin_m=0.02)
    assert strict.com_margin_m >= 0.10 - 1e-6
    assert any(b.startswith("com_polygon") for b in strict.binding)
    _check_planted(robot, strict, q_stand, 0.10)
    _check_planted(robot, loose, q_stand, 0.02)
    assert loose.target_residuals_m["left"] < strict.target_residuals_m["left"] - 0.01
    assert not strict.success and "target:left" in strict.failed
    assert "com_polygon" in strict.failed["target:left"]  # the report says what held it back


# -- bimanual poses from the paper ---------------------------------------------------------------


def test_cooperative_lift_pose(robot, q_stand, solver):
    targets = cooperative_lift_targets(robot, q_stand, box_width_m=0.16)
    assert np.isclose(targets["left"][1], -targets["right"][1])
    res = solve_wholebody(robot, targets, solver=solver)
    assert res.success, res.report()
    _check_planted(robot, res, q_stand, solver.config.com_margin_m)
    pl, pr = robot.pinch_point(res.q, "left"), robot.pinch_point(res.q, "right")
    assert abs(np.linalg.norm(pl - pr) - 0.16) < 2e-3  # the two handles, a box width apart
    assert abs((pl[1] + pr[1]) / 2) < 1e-3  # box on the centreline


def test_handover_pose(robot, q_stand, solver):
    targets = handover_targets(robot, q_stand, gap_m=0.04)
    res = solve_wholebody(robot, targets, solver=solver)
    assert res.success, res.report()
    _check_planted(robot, res, q_stand, solver.config.com_margin_m)
    pl, pr = robot.pinch_point(res.q, "left"), robot.pinch_point(res.q, "right")
    assert pl[1] > 0 > pr[1] and abs(pl[1] - pr[1] - 0.04) < 2e-3  # meeting at the centreline


# -- infeasible requests are reported, never garbage ---------------------------------------------


def test_far_target_reports_the_target_and_keeps_the_feet(robot, q_stand, solver):
    target = robot.pinch_point(q_stand, "left") + np.array([1.0, 0.0, 0.0])
    res = solve_wholebody(robot, {"left": target}, solver=solver)
    assert not res.success
    assert "target:left" in res.failed and "mm from the target" in res.failed["target:left"]
    assert not any(k.startswith(("foot", "com", "joint")) for k in res.failed), res.report()
    _check_planted(robot, res, q_stand, solver.config.com_margin_m)
    assert "FAILED target:left" in res.report()


def test_impossible_com_margin_names_the_com_constraint(robot, q_stand, solver):
    target = robot.pinch_point(q_stand, "left")
    res = solve_wholebody(robot, {"left": target}, solver=solver, com_margin_m=0.2)
    assert not res.success
    assert "com_polygon" in res.failed
    assert "qp" in res.failed and "relaxing: com_polygon" in res.failed["qp"]
    assert _within_limits(robot, res.q)


def test_random_far_targets_never_leave_limits_or_move_feet(robot, q_stand, solver):
    rng = np.random.default_rng(7)
    for _ in range(6):
        side = SIDES[int(rng.integers(2))]
        target = q_stand[:3] + rng.uniform([-0.6, -0.6, -0.3], [0.8, 0.6, 0.6])
        res = solve_wholebody(robot, {side: target}, solver=solver)
        _check_planted(robot, res, q_stand, solver.config.com_margin_m)
        assert res.success == (not res.failed)


def test_bad_input_raises_clear_errors(robot, q_stand, solver):
    with pytest.raises(ValueError, match="side must be one of"):
        solve_wholebody(robot, {"middle": [0.2, 0, 0.1]}, solver=solver)
    with pytest.raises(ValueError, match=r"finite \(3,\)"):
        solve_wholebody(robot, {"left": [0.2, 0.1]}, solver=solver)
    with pytest.raises(ValueError, match="shape"):
        solve_wholebody(robot, {"left": [0.2, 0.1, 0.1]}, q_stand[:-1], solver=solver)
    q = q_stand.copy()
    q[robot.idx_q("FL_calf_joint")] = 0.0
    with pytest.raises(ValueError, match="FL_calf_joint"):
        solve_wholebody(robot, {"left": [0.2, 0.1, 0.1]}, q, solver=solver)
    with pytest.raises(ValueError, match="com_priority"):
        WholeBodyConfig(com_priority="maybe").check()
    with pytest.raises(ValueError, match="dt_s"):
        WholeBodyConfig(dt_s=0.0).check()


# -- incremental form ----------------------------------------------------------------------------


def test_tracking_steps_respect_velocity_limits_and_converge(robot, q_stand):
    dt = 0.01
    tracker = WholeBodySolver(robot, WholeBodyConfig(dt_s=dt))
    tracker.reset(q_stand)
    target = robot.pinch_point(q_stand, "right") + np.array([0.06, 0.05, -0.06])
    vmax = robot.model.velocityLimit
    q_prev = tracker.q
    feet0 = _feet(robot, q_stand)
    for k in range(300):
        res = tracker.step({"right": target})
        v = pin.difference(robot.model, q_prev, res.q)[6:] / dt
        assert np.all(np.abs(v) <= vmax[6:] * (1 + 1e-6) + 1e-9), k
        drift = max(np.linalg.norm(robot.frame_position(res.q, f) - p) for f, p in feet0.items())
        assert drift < 1e-6, k
        q_prev = res.q
    assert res.target_residuals_m["right"] < 1e-3, res.report()
    assert res.max_foot_drift_m < 1e-6


def test_collisions_reported_and_avoided_on_retry(robot, q_stand, solver):
    from calfarm_kin.model import CollisionChecker

    target = robot.pinch_point(q_stand, "right") + np.array([0.0, 0.0, 0.15])
    blind = solve_wholebody(robot, {"right": target}, solver=solver, collision_avoidance="off")
    assert "collision" in blind.failed and "|" in blind.failed["collision"]
    assert CollisionChecker(robot).in_collision(blind.q)
    res = solve_wholebody(robot, {"right": target}, solver=solver)
    assert res.success, res.report()
    assert CollisionChecker(robot).colliding_pairs(res.q) == []
    _check_planted(robot, res, q_stand, solver.config.com_margin_m)


def test_cli_wholebody(capsys):
    import json

    from calfarm_kin.cli import main

    assert main(["wholebody", "--pose", "handover", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["success"] and len(data["q"]) == 27 and max(data["foot_drift_m"].values()) < 1e-6
    assert main(["wholebody", "--left", "1.5", "0", "0.1"]) == 1
    assert "FAILED target:left" in capsys.readouterr().out
    assert main(["wholebody"]) == 2
    assert "no target" in capsys.readouterr().err


def test_com_centring_spreads_the_load(robot, q_stand, solver):
    """The soft CoM-centring task keeps the trunk over the polygon while meeting the targets."""
    targets = cooperative_lift_targets(robot, q_stand)
    off = solve_wholebody(robot, targets, solver=solver, com_centering_weight=0.0)
    on = solve_wholebody(robot, targets, solver=solver)
    assert off.success and on.success, on.report()
    assert on.com_margin_m > off.com_margin_m + 0.03
    assert abs(on.q[0] - q_stand[0]) < abs(off.q[0] - q_stand[0])  # less forward lean


@pytest.mark.parametrize("pose", ["lift", "handover"])
def test_bimanual_pose_stands_in_mujoco(robot, q_stand, solver, pose):
    from calfarm_kin import sim

    make = cooperative_lift_targets if pose == "lift" else handover_targets
    res = solve_wholebody(robot, make(robot, q_stand), solver=solver)
    assert res.success, res.report()
    hold = sim.hold_configuration(robot, res.q, 3.0)
    assert hold.all_feet_in_contact and hold.base_drift_m < 5e-3, hold


def test_one_support_polygon_counter_clockwise_for_planner_and_viewer(robot, q_stand):
    """The solver's polygon and the viewer's (feet in contact) are the same, counter-clockwise."""
    from calfarm_kin.model.support import _signed_area

    planted = support_polygon(robot, q_stand)
    touching = support_polygon(robot, q_stand, contact_tol_m=0.005)
    assert _signed_area(planted) > 0 and _signed_area(touching) > 0
    assert len(touching) == 4
    assert {tuple(np.round(p, 12)) for p in planted} == {tuple(np.round(p, 12)) for p in touching}
    assert com_margin_m(planted, [0.0, 0.0]) == pytest.approx(
        com_margin_m(planted[::-1], [0.0, 0.0])
    )
