"""The closed-form leg IK against Pinocchio's FK and the damped-Newton IK it replaced: random
reachable targets, joints at their limits, targets out of reach, a model without the layout."""

import numpy as np
import pinocchio as pin
import pytest

from calfarm_kin.locomotion.leg_ik import ClosedFormLegIK
from calfarm_kin.locomotion.legs import LegKinematics, nominal_stance
from calfarm_kin.locomotion.walk_world import load_walking_robot
from calfarm_kin.model.robot import Robot


@pytest.fixture(scope="module", params=["calfarm", "stock"])
def legs(request):
    robot = load_walking_robot(request.param)
    return robot, LegKinematics(robot)


def _leg_down(robot, lk, q):
    """(4,) bools: each foot below its thigh axis in the leg's plane (the closed form's root)."""
    pin.forwardKinematics(lk.model, lk.ik_data, q)
    hips = [robot.joint_id(f"{leg}_hip_joint") for leg in ("FL", "FR", "RL", "RR")]
    feet = lk.feet_in_base(q)
    return np.array([lk.ik_data.oMi[h].actInv(f)[2] < 0 for h, f in zip(hips, feet, strict=True)])


def _random_leg_down(robot, lk, rng, n):
    """n full q with random leg joints within limits, every foot on the leg-down root."""
    q0 = nominal_stance(robot)
    out = []
    while len(out) < n:
        q = q0.copy()
        q[lk.q_idx] = rng.uniform(lk.lower, lk.upper)
        if _leg_down(robot, lk, q).all():
            out.append(q)
    return out


def test_closed_form_reaches_random_targets_exactly(legs):
    robot, lk = legs
    assert isinstance(lk.closed_form, ClosedFormLegIK)
    rng = np.random.default_rng(0)
    for q in _random_leg_down(robot, lk, rng, 200):
        targets = lk.feet_in_base(q)
        sol, exact = lk.closed_form.solve(targets)
        assert exact.all()
        assert np.all(sol >= lk.lower) and np.all(sol <= lk.upper)
        assert np.abs(sol - q[lk.q_idx]).max() < 1e-9  # the one solution on this root
        q_sol = q.copy()
        q_sol[lk.q_idx] = sol
        assert np.abs(lk.feet_in_base(q_sol) - targets).max() < 1e-10


def test_closed_form_agrees_with_the_newton_ik(legs):
    robot, lk = legs
    q0 = nominal_stance(robot)
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = q0.copy()
        q[lk.q_idx] += rng.uniform(-0.2, 0.2, lk.q_idx.shape)
        targets = lk.feet_in_base(q)
        newton = lk._newton(q0, targets, 30, 1e-12)
        assert np.abs(lk.ik_base_frame(q0, targets) - newton).max() < 1e-7


def test_joints_at_their_limits_are_recovered(legs):
    robot, lk = legs
    rng = np.random.default_rng(2)
    checked = 0
    for q in _random_leg_down(robot, lk, rng, 60):
        joint = checked % 3
        bound = lk.lower if (checked // 3) % 2 == 0 else lk.upper
        q[lk.q_idx[:, joint]] = bound[:, joint]
        keep = _leg_down(robot, lk, q)
        targets = lk.feet_in_base(q)
        sol, exact = lk.closed_form.solve(targets)
        assert exact[keep].all()
        assert np.all(sol >= lk.lower) and np.all(sol <= lk.upper)
        assert np.abs(sol - q[lk.q_idx])[keep].max(initial=0.0) < 1e-9
        checked += 1


def _closest_reachable(lk, q0, leg, target):
    """Distance from `target` to the leg's reachable set: a grid over the joint limits, then a
    finer grid about its best point (an upper bound within a fraction of a millimetre)."""
    lo, hi = lk.lower[leg], lk.upper[leg]
    best, span = None, hi - lo
    centre = 0.5 * (lo + hi)
    for _ in range(3):
        axes = [
            np.linspace(
                max(lo[j], centre[j] - span[j] / 2), min(hi[j], centre[j] + span[j] / 2), 13
            )
            for j in range(3)
        ]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        q = np.tile(q0, (len(grid), 1))
        dists = []
        for row, g in zip(q, grid, strict=True):
            row[lk.q_idx[leg]] = g
            dists.append(np.linalg.norm(lk.feet_in_base(row)[leg] - target))
        k = int(np.argmin(dists))
        best, centre, span = dists[k], grid[k], span / 6
    return best


@pytest.mark.parametrize(
    "offset",
    [(0.0, 0.1, -0.5), (0.0, 0.1, -0.05), (0.45, 0.1, -0.1), (0.0, 0.4, 0.1), (0.05, 0.03, 0.0)],
    ids=["too far below", "too close", "too far ahead", "too far out", "inside the hip offset"],
)
def test_unreachable_targets_end_at_the_closest_reachable_point(legs, offset):
    """Targets about each hip (y mirrored for the right legs) that no joint angles reach."""
    robot, lk = legs
    q0 = nominal_stance(robot)
    hips = [robot.joint_id(f"{leg}_hip_joint") for leg in ("FL", "FR", "RL", "RR")]
    side = np.array([1.0, -1.0, 1.0, -1.0])[:, None]
    targets = np.array([lk.model.jointPlacements[h].translation for h in hips])
    targets += np.array(offset) * np.hstack([np.ones((4, 1)), side, np.ones((4, 1))])
    sol, exact = lk.closed_form.solve(targets)
    assert not exact.any()
    assert np.all(sol >= lk.lower) and np.all(sol <= lk.upper)
    assert np.array_equal(lk.ik_base_frame(q0, targets), sol)
    q = q0.copy()
    q[lk.q_idx] = sol
    reached = np.linalg.norm(lk.feet_in_base(q) - targets, axis=1)
    for leg in (0, 3):  # a front and a rear leg (their limits differ), left and right
        closest = _closest_reachable(lk, q0, leg, targets[leg])
        assert closest > 1e-3  # out of reach indeed
        assert reached[leg] <= closest + 1e-4


def test_a_model_without_the_go2_layout_falls_back_to_newton(robot):
    model = robot.model.copy()
    jid = robot.joint_id("FL_thigh_joint")
    model.jointPlacements[jid] = pin.SE3(
        pin.rpy.rpyToMatrix(0.0, 0.0, 0.1), np.array(model.jointPlacements[jid].translation)
    )
    tilted = Robot(
        model=model,
        data=model.createData(),
        collision_model=robot.collision_model,
        visual_model=None,
        urdf_path=robot.urdf_path,
        package_dir=robot.package_dir,
        design=robot.design,
    )
    lk = LegKinematics(tilted)
    assert lk.closed_form is None
    q = nominal_stance(robot)
    q_true = q.copy()
    q_true[lk.q_idx] += 0.1
    targets = lk.feet_in_base(q_true)
    q_sol = q.copy()
    q_sol[lk.q_idx] = lk.ik_base_frame(q, targets, iters=10, tol_m=1e-9)
    assert np.abs(lk.feet_in_base(q_sol) - targets).max() < 1e-6
