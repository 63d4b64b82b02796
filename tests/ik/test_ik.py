"""Position IK: scalar chain vs ArmChain and finite differences, closed form vs FK, solvers."""

import math

import numpy as np
import pinocchio as pin
import pytest

from calfarm_kin import ik
from calfarm_kin.kinematics import arm_chain
from calfarm_kin.kinematics.scalar import _ScalarChain

SIDES = ["left", "right"]


def _mid_q(robot, q_stand, side):
    lo, hi = robot.arm_limits(side)
    q = q_stand.copy()
    q[robot.arm_q_indices(side)] = 0.5 * (lo + hi)
    return q


def _samples(robot, side, q, n, seed):
    chain = arm_chain(robot, side, q)
    rng = np.random.default_rng(seed)
    arm = rng.uniform(chain.lower, chain.upper, (n, 3))
    return chain, arm, chain.fk(arm)


def _in_limits(chain, arm_q, eps=0.0):
    arm_q = np.asarray(arm_q)
    return bool(np.all(arm_q >= chain.lower - eps) and np.all(arm_q <= chain.upper + eps))


@pytest.fixture(scope="module")
def q_tilted(robot):
    """Random base pose and leg joints: the frozen part of the chain is not the stance."""
    rng = np.random.default_rng(11)
    q = pin.randomConfiguration(robot.model)
    q[:3] = rng.uniform(-0.5, 0.5, 3)
    return q


# -- the scalar chain used by the single-target solvers ----------------------------------------


@pytest.mark.parametrize("side", SIDES)
def test_scalar_chain_matches_arm_chain_and_finite_differences(robot, q_stand, q_tilted, side):
    for q in (q_stand, q_tilted):
        chain, arm, pts = _samples(robot, side, q, 300, 1)
        sc = ik.checks._chain_for(robot, side, q)
        _, jac = chain.fk_jacobian(arm)
        h = 1e-6
        for a, p, J in zip(arm, pts, jac, strict=False):
            assert np.allclose(sc.fk(*a), p, atol=1e-12)
            p2, j1, j2, j3 = sc.fk_jac(*a)
            assert np.allclose(p2, p, atol=1e-12)
            Js = np.array([j1, j2, j3]).T
            assert np.allclose(Js, J, atol=1e-12)
            fd = np.empty((3, 3))
            for k in range(3):
                d = np.zeros(3)
                d[k] = h
                fd[:, k] = (np.array(sc.fk(*(a + d))) - np.array(sc.fk(*(a - d)))) / (2 * h)
            assert np.max(np.abs(fd - Js)) < 1e-8
        p, j2, j3 = sc.fk_jac_rows(arm[:, 0], arm[:, 1], arm[:, 2])
        assert np.allclose(p.T, pts, atol=1e-12)
        assert np.allclose(j2.T, jac[:, :, 1], atol=1e-12)
        assert np.allclose(j3.T, jac[:, :, 2], atol=1e-12)


def test_chain_cache_follows_the_frozen_legs(robot, q_stand):
    a = ik.checks._chain_for(robot, "left", q_stand)
    q = q_stand.copy()
    q[robot.arm_q_indices("left")] += 0.01  # own arm values do not change the chain
    assert ik.checks._chain_for(robot, "left", q) is a
    q[robot.idx_q("FL_calf_joint")] += 0.1  # the calf does
    b = ik.checks._chain_for(robot, "left", q)
    assert b is not a and not np.allclose(b.o, a.o)


# -- closed form -------------------------------------------------------------------------------


@pytest.mark.parametrize("side", SIDES)
def test_analytic_finds_the_generating_configuration_and_only_exact_ones(
    robot, q_stand, q_tilted, side
):
    for q in (q_stand, q_tilted):
        chain, arm, pts = _samples(robot, side, q, 400, 2)
        counts = []
        for a, p in zip(arm, pts, strict=False):
            sols = ik.solve_analytic(robot, p, side, q)
            counts.append(len(sols))
            assert sols, f"no solution for FK({a})"
            assert min(np.max(np.abs(s.arm_q - a)) for s in sols) < 1e-6
            for s in sols:
                assert _in_limits(chain, s.arm_q)
                assert s.success and s.residual_m < 1e-8
                # independent check through Pinocchio
                assert np.linalg.norm(robot.pinch_point(s.q, side) - p) < 1e-8
                other = np.ones(robot.model.nq, dtype=bool)
                other[robot.arm_q_indices(side)] = False
                assert np.array_equal(s.q[other], q[other])
        assert max(counts) >= 2  # some targets have two branches


def test_analytic_is_empty_far_away(robot, q_stand):
    p = robot.arm_base_point(q_stand, "left")
    for off in ([1.0, 0, 0], [0, 0, -0.5], [0, 0, 0]):
        assert ik.solve_analytic(robot, p + np.array(off), "left") == []


def test_quartic_roots_against_numpy():
    rng = np.random.default_rng(5)
    for _ in range(300):
        c = rng.normal(size=5)
        ours = sorted(ik.analytic._real_quartic_roots(*c))
        ref = sorted(r.real for r in np.roots(c) if abs(r.imag) < 1e-9)
        assert len(ours) == len(ref)
        assert np.allclose(ours, ref, atol=1e-7)


@pytest.mark.parametrize("side", SIDES)
def test_workspace_distance_against_dense_sampling(robot, q_stand, side):
    chain, _, dense = _samples(robot, side, q_stand, 200_000, 3)
    rng = np.random.default_rng(4)
    lo, hi = dense.min(axis=0) - 0.02, dense.max(axis=0) + 0.02
    checked = 0
    while checked < 6:
        t = rng.uniform(lo, hi)
        sampled = float(np.min(np.linalg.norm(dense - t, axis=1)))
        d, arm = ik.workspace_distance(robot, t, side, q_stand)
        assert _in_limits(chain, arm)
        assert abs(np.linalg.norm(chain.fk(arm)[0] - t) - d) < 1e-12
        assert d <= sampled + 1e-12  # never worse than the samples
        assert sampled - d < 2.5e-3  # and samples get close to it
        checked += 1
    assert ik.workspace_distance(robot, chain.fk(np.array([0.05, -0.5, 0.3]))[0], side)[0] == 0.0


# -- DLS ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("side", SIDES)
def test_dls_reach_solves_every_reachable_target_without_polish_mostly(robot, q_stand, side):
    q = _mid_q(robot, q_stand, side)
    chain, _, pts = _samples(robot, side, q, 300, 6)
    polished = 0
    for p in pts:
        r = ik.solve_dls(robot, p, side, q)
        assert r.success and r.residual_m <= ik.DEFAULT_TOL_M
        assert _in_limits(chain, r.arm_q)
        assert abs(np.linalg.norm(robot.pinch_point(r.q, side) - p) - r.residual_m) < 1e-12
        polished += r.polish == "closed-form"
        raw = ik.solve_dls(robot, p, side, q, polish=False)
        assert raw.polish == ""
    assert polished <= 3


def test_dls_unreachable_is_best_effort_near_the_true_distance(robot, q_stand):
    q = _mid_q(robot, q_stand, "left")
    chain, arm, pts = _samples(robot, "left", q, 10, 7)
    rng = np.random.default_rng(8)
    n = 0
    for p in pts:
        t = p + rng.normal(0, 0.03, 3)
        d, _ = ik.workspace_distance(robot, t, "left", q)
        if d < 2e-3:
            continue
        for solver in (ik.solve_dls, ik.solve_qp):
            r = solver(robot, t, "left", q)
            assert not r.success and _in_limits(chain, r.arm_q)
            assert d - 1e-9 <= r.residual_m <= d + 1e-3
        n += 1
    assert n >= 4


def test_track_mode_moves_smoothly_along_a_smooth_target_path(robot, q_stand):
    side = "left"
    chain = arm_chain(robot, side, q_stand)
    s = np.linspace(0, 1, 200)
    path = np.stack([0.02 + 0.06 * s, -0.3 - 0.6 * s, -0.6 + 1.2 * np.sin(1.5 * s)], axis=1)
    _, jac = chain.fk_jacobian(path)
    assert np.linalg.svd(jac, compute_uv=False)[:, -1].min() > 0.01  # away from singularities
    targets = chain.fk(path)
    q = q_stand.copy()
    q[robot.arm_q_indices(side)] = path[0]
    prev = path[0]
    jumps = []
    for t in targets:
        r = ik.solve_dls(robot, t, side, q, mode="track")
        assert r.success
        jumps.append(np.max(np.abs(r.arm_q - prev)))
        prev, q = r.arm_q, r.q
    step = np.max(np.abs(np.diff(path, axis=0)))
    assert max(jumps) < 5 * step  # no branch switches, no jumps


def test_reach_may_switch_branch_where_track_does_not(robot, q_stand):
    """Reach keeps the lowest residual from spread starts; track stays on the current branch."""
    side = "left"
    chain = arm_chain(robot, side, q_stand)
    for a in np.random.default_rng(9).uniform(chain.lower, chain.upper, (50, 3)):
        p = chain.fk(a)[0]
        sols = ik.solve_analytic(robot, p, side, q_stand)
        if len(sols) < 2:
            continue
        q = sols[1].q
        r = ik.solve_dls(robot, p + 1e-4, side, q, mode="track")
        assert np.max(np.abs(r.arm_q - sols[1].arm_q)) < 0.05
        return
    pytest.fail("no two-branch target found")


def test_slider_cap_bounds_the_slider_and_matches_capped_reachability(robot, q_stand):
    side = "left"
    q = _mid_q(robot, q_stand, side)
    chain, arm, pts = _samples(robot, side, q, 60, 10)
    cap = 0.04
    for p in pts:
        r = ik.solve_dls(robot, p, side, q, slider_cap=cap)
        assert r.arm_q[0] <= cap + 1e-15 and _in_limits(chain, r.arm_q)
        capped_ok = any(s.arm_q[0] <= cap for s in ik.solve_analytic(robot, p, side, q))
        assert r.success == capped_ok
    # reach starts sit at the cap: a target at the cap's slider extension is reached with it
    a = np.array([cap, -0.6, 0.4])
    r = ik.solve_dls(robot, chain.fk(a)[0], side, q, slider_cap=cap)
    assert r.success
    with pytest.raises(ValueError, match="slider_cap"):
        ik.solve_dls(robot, pts[0], side, q, slider_cap=0.5)


# -- QP ----------------------------------------------------------------------------------------


def test_qp_reaches_targets_and_respects_limits(robot, q_stand):
    side = "right"
    q = _mid_q(robot, q_stand, side)
    chain, _, pts = _samples(robot, side, q, 40, 12)
    for p in pts:
        r = ik.solve_qp(robot, p, side, q)
        assert r.success and _in_limits(chain, r.arm_q)
    r = ik.solve_qp(robot, pts[0], side, q, qp_solver="daqp")
    assert r.success and r.method == "qp-reach"


def test_qp_start_at_a_limit_works_and_outside_is_projected(robot, q_stand):
    side = "left"
    lo, hi = robot.arm_limits(side)
    chain = arm_chain(robot, side, q_stand)
    target = chain.fk(np.array([0.06, -0.8, 0.3]))[0]
    for corner in (lo, hi, np.array([lo[0], hi[1], lo[2]])):
        q = q_stand.copy()
        q[robot.arm_q_indices(side)] = corner
        r = ik.solve_qp(robot, target, side, q)
        assert r.success and _in_limits(chain, r.arm_q)
        r = ik.solve_qp(robot, target, side, q, mode="track")
        assert _in_limits(chain, r.arm_q) and r.residual_m <= r.start_residual_m
    q = q_stand.copy()
    q[robot.arm_q_indices(side)] = [hi[0] + 0.01, 0.0, 0.0]
    for solve in (ik.solve_qp, ik.solve_dls):  # both project the start onto the limits
        r = solve(robot, target, side, q)
        assert r.success and _in_limits(chain, r.arm_q)
        assert r.start_residual_m == pytest.approx(
            np.linalg.norm(chain.fk(np.array([hi[0], 0.0, 0.0]))[0] - target)
        )
    with pytest.raises(ValueError, match="not installed; available"):
        ik.solve_qp(robot, target, side, q_stand, qp_solver="nosuchsolver")


# -- batch and bimanual ------------------------------------------------------------------------


@pytest.mark.parametrize("side", SIDES)
def test_batch_matches_single_solves(robot, q_stand, side):
    chain, _, pts = _samples(robot, side, q_stand, 500, 13)
    rng = np.random.default_rng(14)
    targets = np.vstack([pts, pts[:40] + rng.normal(0, 0.03, (40, 3))])
    b = ik.solve_dls_batch(robot, targets, side, q_stand)
    assert b.q.shape == (540, robot.model.nq) and b.arm_q.shape == (540, 3)
    assert np.all(b.success[:500])
    assert _in_limits(chain, b.arm_q)
    res = np.linalg.norm(chain.fk(b.arm_q) - targets, axis=1)
    assert np.allclose(res, b.residual_m, atol=1e-12)
    assert np.array_equal(b.success, b.residual_m <= ik.DEFAULT_TOL_M)
    for i in range(500, 540):
        d, _ = ik.workspace_distance(robot, targets[i], side, q_stand)
        assert b.success[i] == (d <= ik.DEFAULT_TOL_M) or abs(d - ik.DEFAULT_TOL_M) < 1e-5
        assert b.residual_m[i] >= d - 1e-9
    empty = ik.solve_dls_batch(robot, np.zeros((0, 3)), side, q_stand)
    assert empty.arm_q.shape == (0, 3)


def test_bimanual_solves_both_arms_in_one_configuration(robot, q_stand):
    lt = arm_chain(robot, "left", q_stand).fk(np.array([0.05, -0.9, -0.5]))[0]
    rt = arm_chain(robot, "right", q_stand).fk(np.array([0.03, -0.4, 0.6]))[0]
    res = ik.solve_bimanual(robot, {"left": lt, "right": rt}, q_stand)
    assert res.success and res.left.success and res.right.success
    assert np.linalg.norm(robot.pinch_point(res.q, "left") - lt) <= ik.DEFAULT_TOL_M
    assert np.linalg.norm(robot.pinch_point(res.q, "right") - rt) <= ik.DEFAULT_TOL_M
    moved = np.zeros(robot.model.nq, dtype=bool)
    moved[robot.arm_q_indices("left")] = moved[robot.arm_q_indices("right")] = True
    assert np.array_equal(res.q[~moved], q_stand[~moved])
    res_qp = ik.solve_bimanual(robot, {"left": lt, "right": rt}, q_stand, method="qp")
    assert res_qp.success
    with pytest.raises(ValueError, match="method must be one of"):
        ik.solve_bimanual(robot, {"left": lt, "right": rt}, q_stand, method="magic")


# -- bad input ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "target",
    [
        [0.1, 0.2],
        [0.1, 0.2, 0.3, 0.4],
        [0.1, math.nan, 0.0],
        [math.inf, 0, 0],
        "abc",
        None,
        np.zeros((1, 3)),
        3.0,
    ],
)
def test_bad_targets_raise_value_error(robot, target):
    for fn in (ik.solve_dls, ik.solve_qp, ik.solve_analytic, ik.workspace_distance):
        with pytest.raises(ValueError, match="three finite numbers"):
            fn(robot, target, "left")


def test_bad_side_q_mode_and_params(robot, q_stand):
    t = [0.2, 0.1, 0.1]
    for fn in (ik.solve_dls, ik.solve_qp, ik.solve_analytic):
        with pytest.raises(ValueError, match="left"):
            fn(robot, t, "middle")
        with pytest.raises(ValueError, match=r"shape \(27,\)"):
            fn(robot, t, "left", np.zeros(5))
    bad_q = q_stand.copy()
    bad_q[0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        ik.solve_dls(robot, t, "left", bad_q)
    with pytest.raises(ValueError, match="'reach' or 'track'"):
        ik.solve_dls(robot, t, "left", mode="walk")
    with pytest.raises(ValueError, match="damping"):
        ik.solve_dls(robot, t, "left", damping=-1.0)
    with pytest.raises(ValueError, match="max_iterations"):
        ik.solve_dls(robot, t, "left", max_iterations=0)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        ik.solve_dls_batch(robot, np.zeros((4, 2)), "left")
    with pytest.raises(ValueError, match="non-finite"):
        ik.solve_dls_batch(robot, np.full((2, 3), np.nan), "left")
    with pytest.raises(ValueError, match="left"):
        ik.solve_dls_batch(robot, np.zeros((2, 3)), "up")


def test_closed_form_branch_for_a_slider_normal_to_the_pitch_axis(robot, q_stand):
    """The shipped arm's pitch axis is not normal to the slider (the quartic branch); a chain
    with the slider made normal to it takes the other branch, checked the same way."""
    import dataclasses

    chain = arm_chain(robot, "left", q_stand)
    u = chain.pitch_rotation @ chain.pitch_axis  # pitch axis in the slider frame
    s = chain.slide_axis - (chain.slide_axis @ u) * u
    normal = dataclasses.replace(chain, slide_axis=s / np.linalg.norm(s))
    sc = _ScalarChain(normal)
    assert abs(sc.m) < 1e-12 and abs(_ScalarChain(chain).m) > 1e-3
    rng = np.random.default_rng(15)
    arm = rng.uniform(chain.lower, chain.upper, (300, 3))
    for a, p in zip(arm, normal.fk(arm), strict=False):
        sols = ik.analytic._analytic_arm(sc, tuple(p))
        assert sols and min(np.max(np.abs(np.array(x) - a)) for x, _ in sols) < 1e-6
        for x, r in sols:
            assert np.linalg.norm(normal.fk(np.array(x))[0] - p) < 1e-8 and r < 1e-8
