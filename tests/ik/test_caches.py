"""Derived tables live on the robot: a changed limit or another model never gets a stale answer."""

import re

import numpy as np
import pytest

import calfarm_kin as ck
from calfarm_kin import ik

TARGET = (0.25, 0.12, 0.03)  # the left arm reaches it with the slider near 0.096 m
CAP_M = 0.02


def _all_answers(robot, q=None):
    """Slider value of every single-arm solver's answer for TARGET (left arm)."""
    q = robot.standing_configuration() if q is None else q
    out = {
        "dls-reach": ik.solve_dls(robot, TARGET, "left", q).arm_q,
        "dls-track": ik.solve_dls(robot, TARGET, "left", q, mode="track").arm_q,
        "qp": ik.solve_qp(robot, TARGET, "left", q).arm_q,
        "batch": ik.solve_dls_batch(robot, np.array([TARGET]), "left", q).arm_q[0],
        "bimanual": ik.solve_bimanual(
            robot, {"left": TARGET, "right": (0.25, -0.12, 0.03)}, q
        ).left.arm_q,
    }
    for k, res in enumerate(ik.solve_analytic(robot, TARGET, "left", q)):
        out[f"analytic-{k}"] = res.arm_q
    return out


def test_a_changed_limit_is_honoured_by_every_solver():
    robot = ck.load_robot()
    before = _all_answers(robot)
    assert before["dls-reach"][0] > 0.08  # the unconstrained answer uses the slider
    i = robot.idx_q("FL_arm_slide_joint")
    robot.model.upperPositionLimit[i] = CAP_M
    after = _all_answers(robot)
    for name, arm in after.items():
        assert arm[0] <= CAP_M + 1e-12, name
    fresh = ck.load_robot()
    fresh.model.upperPositionLimit[i] = CAP_M
    expected = _all_answers(fresh)
    for name in ("dls-reach", "dls-track", "qp", "batch", "bimanual"):
        np.testing.assert_allclose(after[name], expected[name], atol=1e-12, err_msg=name)


def test_a_new_model_object_rebuilds_the_tables():
    robot = ck.load_robot()
    ik.solve_dls(robot, TARGET, "left")
    other = ck.load_robot()
    i = other.idx_q("FL_arm_slide_joint")
    other.model.upperPositionLimit[i] = CAP_M
    robot.model = other.model
    robot.data = other.model.createData()
    assert ik.solve_dls(robot, TARGET, "left").arm_q[0] <= CAP_M + 1e-12


def test_invalidate_caches_after_an_unwatched_edit():
    robot = ck.load_robot()
    ik.solve_dls(robot, TARGET, "left")
    assert robot._caches
    robot.invalidate_caches()
    assert not robot._caches


@pytest.fixture(scope="module")
def short_stroke_urdf(tmp_path_factory):
    """The shipped URDF with the left slider's stroke cut to 0.03 m: a second, different robot."""
    text = ck.model.shipped_urdf_path().read_text()
    block = re.search(r'<joint name="FL_arm_slide_joint".*?</joint>', text, re.S).group(0)
    short = re.sub(r'upper="[^"]+"', 'upper="0.03"', block, count=1)
    assert short != block
    path = tmp_path_factory.mktemp("urdf") / "short_stroke.urdf"
    path.write_text(text.replace(block, short))
    return path


def test_two_robots_from_different_urdfs_never_share_an_answer(short_stroke_urdf):
    a = ck.load_robot()
    b = ck.load_robot(short_stroke_urdf)
    assert b.arm_limits("left")[1][0] == pytest.approx(0.03)
    for _ in range(2):  # interleaved, so each call could hit the other's
        ra = _all_answers(a)
        rb = _all_answers(b)
        assert ra["dls-reach"][0] > 0.08
        for name, arm in rb.items():
            assert arm[0] <= 0.03 + 1e-12, name
    np.testing.assert_allclose(
        _all_answers(a)["dls-reach"], _all_answers(ck.load_robot())["dls-reach"]
    )
