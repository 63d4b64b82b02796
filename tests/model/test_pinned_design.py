"""The paper's numbers and the design limits, pinned as literals with their source.

Every other test reads its numbers from the model; these hold the model to the paper, so a design
number changed by 2 mm or 2 degrees fails here (README: heights to +-0.5 mm).
"""

import itertools
import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize

from calfarm_kin.design import SIDES, param, side_prefix
from calfarm_kin.kinematics import arm_chain
from calfarm_kin.model.urdf import shipped_urdf_path, stock_go2_urdf_path

HEIGHT_TOL_M = 0.5e-3  # README "Workspace": 0.010 / 0.180 / 0.340 m, stated to the millimetre
URDF_TOL = 1e-8  # the URDF writes 9 significant digits

# paper Sec. III "Joint configuration" and "Locomotion trade-off"
PAPER_STROKE_M = 0.105
PAPER_GRIPPER_OPENING_M = 0.04
PAPER_KNEE_STOP_DEG = 8.0
# paper Sec. III "Workspace" / Fig. 3
PAPER_ARM_BASE_HEIGHT_M = 0.180
PAPER_PINCH_MIN_M = 0.010
PAPER_PINCH_MAX_M = 0.340
# design limits (design.py; README "The arm")
PITCH_UP_DEG, PITCH_DOWN_DEG, YAW_DEG = -115.0, 13.0, 90.0
# design.py masses per arm: housing 60 g + stepper 80 g + carriage 20 g + two XL430 (57.2 g each)
# + gripper body 45 g + two fingers (8 g each) = 335.4 g; two arms
ADDED_MASS_KG = 2 * (0.060 + 0.080 + 0.020 + 2 * 0.0572 + 0.045 + 2 * 0.008)
# README "The robot model" link table
LINK_MASS_KG = {
    "arm_base": 0.140,
    "arm_carriage": 0.077,
    "arm_pitch_link": 0.0572,
    "gripper_base": 0.045,
    "finger_a": 0.008,
    "finger_b": 0.008,
}


def _urdf_joint(root, name):
    return root.find(f"joint[@name='{name}']")


def _urdf_limit(root, name):
    lim = _urdf_joint(root, name).find("limit")
    return float(lim.get("lower")), float(lim.get("upper"))


@pytest.fixture(scope="module")
def urdf():
    return ET.parse(shipped_urdf_path()).getroot()


@pytest.mark.parametrize("side", SIDES)
def test_arm_joint_limits_are_the_papers_and_the_designs(robot, urdf, side):
    p = side_prefix(side)
    expected = {
        f"{p}_arm_slide_joint": (0.0, PAPER_STROKE_M),
        f"{p}_arm_pitch_joint": (math.radians(PITCH_UP_DEG), math.radians(PITCH_DOWN_DEG)),
        f"{p}_arm_yaw_joint": (-math.radians(YAW_DEG), math.radians(YAW_DEG)),
        f"{p}_gripper_joint": (0.0, PAPER_GRIPPER_OPENING_M / 2),
        f"{p}_gripper_mimic_joint": (0.0, PAPER_GRIPPER_OPENING_M / 2),
    }
    for name, (lo, hi) in expected.items():
        assert _urdf_limit(urdf, name) == pytest.approx((lo, hi), abs=URDF_TOL), name
        i = robot.idx_q(name)
        got = (robot.model.lowerPositionLimit[i], robot.model.upperPositionLimit[i])
        assert got == pytest.approx((lo, hi), abs=URDF_TOL), name


@pytest.mark.parametrize("side", SIDES)
def test_gripper_opens_to_4_cm_between_the_pads(robot, q_stand, side):
    q = q_stand.copy()
    q[robot.idx_q(robot.gripper_joint_name(side))] = robot.model.upperPositionLimit[
        robot.idx_q(robot.gripper_joint_name(side))
    ]
    closed = robot.gripper_opening_m(q_stand, side)
    assert robot.gripper_opening_m(q, side) - closed == pytest.approx(
        PAPER_GRIPPER_OPENING_M, abs=1e-9
    )


def test_knee_stop_is_8_degrees_on_the_front_calves_only(robot, urdf):
    stock = ET.parse(stock_go2_urdf_path()).getroot()
    for leg in ("FL", "FR", "RL", "RR"):
        name = f"{leg}_calf_joint"
        lo0, hi0 = _urdf_limit(stock, name)
        lo, hi = _urdf_limit(urdf, name)
        stop = math.radians(PAPER_KNEE_STOP_DEG) if leg in ("FL", "FR") else 0.0
        assert (lo - lo0, hi - hi0) == pytest.approx((stop, 0.0), abs=1e-8), name
        assert robot.model.lowerPositionLimit[robot.idx_q(name)] == pytest.approx(lo, abs=1e-12)


@pytest.mark.parametrize("side", SIDES)
def test_arm_base_is_180_mm_above_the_floor_in_stance(robot, q_stand, side):
    z = robot.arm_base_point(q_stand, side)[2] - robot.lowest_foot_point_z(q_stand)
    assert abs(z - PAPER_ARM_BASE_HEIGHT_M) <= HEIGHT_TOL_M, z


def _height_extremes(chain):
    """(lowest, highest) pinch-point z over the joint box: bounded descent from a 3^3 grid."""
    lo, hi = chain.lower, chain.upper
    out = []
    for sign in (1.0, -1.0):
        best = math.inf
        for x0 in itertools.product(*[np.linspace(a, b, 3) for a, b in zip(lo, hi, strict=True)]):
            res = minimize(
                lambda x, s=sign: s * chain.fk(x[None])[0, 2],
                np.array(x0),
                bounds=list(zip(lo, hi, strict=True)),
                method="L-BFGS-B",
            )
            best = min(best, res.fun)
        out.append(sign * best)
    return tuple(out)


@pytest.mark.parametrize("side", SIDES)
def test_pinch_point_spans_10_mm_to_340_mm(robot, q_stand, side):
    floor = robot.lowest_foot_point_z(q_stand)
    low, high = (z - floor for z in _height_extremes(arm_chain(robot, side, q_stand)))
    assert abs(low - PAPER_PINCH_MIN_M) <= HEIGHT_TOL_M, low
    assert abs(high - PAPER_PINCH_MAX_M) <= HEIGHT_TOL_M, high


def test_added_mass_is_the_design_tables_sum(robot):
    stock = pin.buildModelFromUrdf(str(stock_go2_urdf_path()), pin.JointModelFreeFlyer())
    added = robot.total_mass_kg() - sum(i.mass for i in stock.inertias)
    assert added == pytest.approx(ADDED_MASS_KG, abs=1e-9)
    assert ADDED_MASS_KG == pytest.approx(0.6708, abs=1e-12)


@pytest.mark.parametrize("side", SIDES)
def test_link_masses_are_the_readme_table(urdf, side):
    """The README prints them to the gram; the summed test above holds the exact total."""
    p = side_prefix(side)
    for suffix, mass in LINK_MASS_KG.items():
        link = urdf.find(f"link[@name='{p}_{suffix}']")
        assert float(link.find("inertial/mass").get("value")) == pytest.approx(mass, abs=0.5e-3)


# --- an arm FK from the design table alone: no URDF, no Pinocchio


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def design_pinch_in_calf(side, q1, q2, q3):
    """Pinch point in the calf frame: base on the calf's inner face, slider down the calf axis,
    pitch about the stance-lateral axis (frame level in the standing stance), yaw 20 mm below,
    the pinch point `reach` ahead of the yaw axis and `finger_drop` below it."""
    inboard = -1.0 if side == "left" else 1.0
    hip = param("stance_hip_rad") * (1.0 if side == "left" else -1.0)
    tilt = -(param("stance_thigh_rad") + param("stance_calf_rad"))
    base = np.array(
        [
            param("arm_base_forward_m"),
            inboard * param("arm_base_inboard_m"),
            -param("arm_base_along_calf_m"),
        ]
    )
    carriage = base + np.array([0.0, 0.0, -q1])
    level = _ry(tilt) @ _rx(-hip)  # URDF rpy (r, p, 0) = Ry(p) Rx(r)
    pitch = level @ _ry(q2)
    yaw_axis = np.array([0.0, 0.0, -param("pitch_to_yaw_m")])
    tip = _rz(q3) @ np.array([param("yaw_to_pinch_reach_m"), 0.0, -param("finger_drop_m")])
    return carriage + pitch @ (yaw_axis + tip)


@pytest.mark.parametrize("side", SIDES)
def test_design_table_fk_matches_the_model_over_the_full_ranges(robot, q_stand, side):
    p = side_prefix(side)
    grid = itertools.product(
        np.linspace(0.0, PAPER_STROKE_M, 8),
        np.linspace(math.radians(PITCH_UP_DEG), math.radians(PITCH_DOWN_DEG), 15),
        np.linspace(-math.radians(YAW_DEG), math.radians(YAW_DEG), 15),
    )
    data = robot.model.createData()
    calf, pinch = robot.frame_id(f"{p}_calf"), robot.frame_id(robot.pinch_frame_name(side))
    idx = robot.arm_q_indices(side)
    worst = 0.0
    for arm_q in grid:
        q = q_stand.copy()
        q[idx] = arm_q
        pin.framesForwardKinematics(robot.model, data, q)
        model = (data.oMf[calf].inverse() * data.oMf[pinch]).translation
        worst = max(worst, np.abs(model - design_pinch_in_calf(side, *arm_q)).max())
    assert worst < URDF_TOL, worst


def test_design_table_fk_is_not_trivially_satisfied():
    """The oracle itself moves by the stroke, the reach and the drop where it should."""
    a = design_pinch_in_calf("left", 0.0, 0.0, 0.0)
    b = design_pinch_in_calf("left", PAPER_STROKE_M, 0.0, 0.0)
    assert np.linalg.norm(b - a) == pytest.approx(PAPER_STROKE_M, abs=1e-12)
    c = design_pinch_in_calf("left", 0.0, 0.0, math.pi)
    assert np.linalg.norm(c - a) == pytest.approx(2 * param("yaw_to_pinch_reach_m"), abs=1e-12)
