"""Property tests over random targets and starts: the solvers' promises hold for any input."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from calfarm_kin import ik
from calfarm_kin.kinematics import arm_chain

_SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
unit = st.floats(0.0, 1.0)
sides = st.sampled_from(["left", "right"])


def _start(robot, q_stand, side, f):
    lo, hi = robot.arm_limits(side)
    q = q_stand.copy()
    q[robot.arm_q_indices(side)] = lo + np.asarray(f) * (hi - lo)
    return q


def _target(robot, q_stand, side, f, pad_m):
    """A point in the workspace's bounding box grown by pad_m (reachable or not)."""
    chain = arm_chain(robot, side, q_stand)
    corners = chain.fk(np.array(np.meshgrid(*zip(chain.lower, chain.upper, strict=False))).reshape(3, -1).T)
    grid = chain.fk(np.random.default_rng(0).uniform(chain.lower, chain.upper, (4000, 3)))
    pts = np.vstack([corners, grid])
    lo, hi = pts.min(axis=0) - pad_m, pts.max(axis=0) + pad_m
    return lo + np.asarray(f) * (hi - lo)


def _held(robot, q_in, r, side):
    lo, hi = robot.arm_limits(side)
    assert np.all(r.arm_q >= lo) and np.all(r.arm_q <= hi)
    other = np.ones(robot.model.nq, dtype=bool)
    other[robot.arm_q_indices(side)] = False
    assert np.array_equal(r.q[other], q_in[other])


@settings(max_examples=40, **_SETTINGS)
@given(
    side=sides,
    tf=st.tuples(unit, unit, unit),
    sf=st.tuples(unit, unit, unit),
    mode=st.sampled_from(["reach", "track"]),
)
def test_dls_limits_monotone_and_success_iff_reachable(robot, q_stand, side, tf, sf, mode):
    q = _start(robot, q_stand, side, sf)
    t = _target(robot, q_stand, side, tf, 0.03)
    r = ik.solve_dls(robot, t, side, q, mode=mode)
    _held(robot, q, r, side)
    assert r.residual_m <= r.start_residual_m + 1e-12
    assert abs(np.linalg.norm(robot.pinch_point(r.q, side) - t) - r.residual_m) < 1e-12
    if mode == "reach":
        d, _ = ik.workspace_distance(robot, t, side, q)
        if abs(d - ik.DEFAULT_TOL_M) > 1e-6:  # not on the tolerance's knife edge
            assert r.success == (d <= ik.DEFAULT_TOL_M)
        assert r.residual_m >= d - 1e-9
        if ik.solve_analytic(robot, t, side, q):
            assert r.success


@settings(max_examples=40, **_SETTINGS)
@given(side=sides, tf=st.tuples(unit, unit, unit))
def test_reachable_targets_always_succeed(robot, q_stand, side, tf):
    """Targets that are FK of random configurations: analytic and DLS reach both succeed."""
    chain = arm_chain(robot, side, q_stand)
    t = chain.fk(chain.lower + np.asarray(tf) * (chain.upper - chain.lower))[0]
    assert ik.solve_analytic(robot, t, side, q_stand)
    assert ik.solve_dls(robot, t, side, q_stand).success


@settings(max_examples=12, **_SETTINGS)
@given(side=sides, tf=st.tuples(unit, unit, unit), sf=st.tuples(unit, unit, unit))
def test_qp_limits_monotone_and_success_iff_reachable(robot, q_stand, side, tf, sf):
    q = _start(robot, q_stand, side, sf)
    t = _target(robot, q_stand, side, tf, 0.02)
    r = ik.solve_qp(robot, t, side, q)
    _held(robot, q, r, side)
    assert r.residual_m <= r.start_residual_m + 1e-12
    d, _ = ik.workspace_distance(robot, t, side, q)
    if r.success:
        assert d <= ik.DEFAULT_TOL_M + 1e-9
    if ik.solve_analytic(robot, t, side, q):  # no closed-form help: the QP itself gets it
        assert r.success and r.polish == ""
    assert r.residual_m >= d - 1e-9


@settings(max_examples=30, **_SETTINGS)
@given(
    side=sides,
    t=st.tuples(*[st.floats(-1e6, 1e6, allow_nan=False)] * 3),
    sf=st.tuples(unit, unit, unit),
)
def test_any_finite_target_is_handled(robot, q_stand, side, t, sf):
    q = _start(robot, q_stand, side, sf)
    for mode in ("reach", "track"):
        r = ik.solve_dls(robot, t, side, q, mode=mode, max_iterations=20)
        _held(robot, q, r, side)
        assert np.isfinite(r.residual_m) and r.residual_m <= r.start_residual_m + 1e-9
    for s in ik.solve_analytic(robot, t, side, q):
        _held(robot, q, s, side)
    b = ik.solve_dls_batch(robot, [t], side, q, max_iterations=20)
    lo, hi = robot.arm_limits(side)
    assert np.all(b.arm_q >= lo) and np.all(b.arm_q <= hi) and np.isfinite(b.residual_m[0])
