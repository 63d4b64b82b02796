"""Gait schedule, footholds, swing curve, balance QP, command checking: no MuJoCo."""

import math

import numpy as np
import pytest

from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.balance import balance_qp, wrench_matrix
from calfarm_kin.locomotion.footholds import raibert_foothold
from calfarm_kin.locomotion.gait import GaitSchedule, stand, trot
from calfarm_kin.locomotion.interface import CommandLimits, check_command
from calfarm_kin.locomotion.swing import swing_position

FEET = np.array(
    [[0.17, 0.16, -0.31], [0.17, -0.16, -0.31], [-0.21, 0.16, -0.31], [-0.21, -0.16, -0.31]]
)


def test_trot_alternates_diagonal_pairs():
    g = trot(period_s=0.5)
    for t in np.linspace(0.0, 2.0, 41)[:-1] + 0.003:
        s = g.in_stance(t)
        assert s[0] == s[3] and s[1] == s[2] and s[0] != s[1]
    assert g.in_stance(0.01).tolist() == [True, False, False, True]
    assert g.in_stance(0.26).tolist() == [False, True, True, False]


def test_swing_progress_and_remaining_times():
    g = trot(period_s=0.5)
    t = 0.25 + 0.1  # FL and RR are 0.1 s into their 0.25 s swing
    assert g.swing_progress(t)[0] == pytest.approx(0.4)
    assert g.swing_progress(t)[1] == 0.0
    assert g.swing_remaining_s(t)[0] == pytest.approx(0.15)
    assert g.stance_remaining_s(t)[1] == pytest.approx(0.15)
    assert stand().in_stance(1.234).all()


def test_bad_gait_rejected():
    with pytest.raises(CalfarmError, match="period_s"):
        GaitSchedule("x", 0.0, 0.5, (0, 0, 0, 0))
    with pytest.raises(CalfarmError, match="duty"):
        GaitSchedule("x", 0.5, 1.5, (0, 0, 0, 0))


def test_foothold_at_rest_is_the_hip_spot_and_moves_with_speed():
    hip = np.array([0.2, 0.15])
    assert np.allclose(raibert_foothold(hip, [0, 0], [0, 0], 0.0, 0.25, 0.1), hip)
    fwd = raibert_foothold(hip, [0.3, 0], [0.3, 0], 0.0, 0.25, 0.0)
    assert fwd[0] == pytest.approx(0.2 + 0.3 * 0.25 / 2)
    # slower than commanded: step shorter (capture-point feedback)
    slow = raibert_foothold(hip, [0.1, 0], [0.3, 0], 0.0, 0.25, 0.0)
    assert slow[0] < fwd[0]
    far = raibert_foothold(hip, [5.0, 0], [0.0, 0], 0.0, 0.25, 0.0, max_offset_m=0.1)
    assert np.linalg.norm(far - hip) == pytest.approx(0.1)


def test_swing_curve_endpoints_and_apex():
    a, b = np.array([0.0, 0.0, 0.02]), np.array([0.1, 0.0, 0.02])
    assert np.allclose(swing_position(a, b, 0.0, clearance_m=0.07), a)
    assert np.allclose(swing_position(a, b, 1.0, clearance_m=0.07), b)
    mid = swing_position(a, b, 0.5, clearance_m=0.07)
    assert mid[2] == pytest.approx(0.09) and mid[0] == pytest.approx(0.05)
    zs = [swing_position(a, b, s, clearance_m=0.07)[2] for s in np.linspace(0, 1, 51)]
    assert max(zs) == pytest.approx(0.09)


def test_balance_forces_carry_the_weight_within_the_cone():
    mg = 16.76 * 9.81
    res = balance_qp(FEET, [True] * 4, [0, 0, mg, 0, 0, 0], mu=0.4)
    assert res.solved
    assert res.forces_n.sum(axis=0) == pytest.approx([0, 0, mg], abs=1e-3)
    moment = sum(np.cross(r, f) for r, f in zip(FEET, res.forces_n, strict=True))
    assert np.allclose(moment, 0, atol=1e-3)
    f = res.forces_n
    assert np.all(np.abs(f[:, :2]) <= 0.4 * f[:, 2:3] + 1e-6)


def test_balance_swing_feet_carry_nothing_and_cone_limits_shear():
    mg = 16.76 * 9.81
    res = balance_qp(FEET, [True, False, False, True], [40.0, 0, mg, 0, 0, 0], mu=0.1)
    assert np.all(res.forces_n[[1, 2]] == 0)
    f = res.forces_n[[0, 3]]
    assert np.all(np.abs(f[:, :2]) <= 0.1 * f[:, 2:3] + 1e-6)
    assert f[:, 0].sum() < 40.0  # the cone cannot give all the shear asked for
    # an independent check of the wrench map: A f equals the summed forces and moments
    a = wrench_matrix(FEET)
    ff = np.random.default_rng(0).normal(size=12)
    fr = ff.reshape(4, 3)
    moments = sum(np.cross(r, x) for r, x in zip(FEET, fr, strict=True))
    assert np.allclose(a @ ff, np.concatenate([fr.sum(0), moments]))


def test_commands_checked_and_clipped():
    c = check_command(0.3, 0.0, 0.1)
    assert c.as_array().tolist() == [0.3, 0.0, 0.1] and c.clipped == ()
    lim = CommandLimits()
    c = check_command(5.0, -5.0, 0.0)
    assert c.vx == lim.vx_m_s and c.vy == -lim.vy_m_s
    assert len(c.clipped) == 2 and "vx" in c.clipped[0]
    for bad in (math.nan, math.inf, "fast", None):
        with pytest.raises(CalfarmError, match="vx"):
            check_command(bad, 0.0, 0.0)
