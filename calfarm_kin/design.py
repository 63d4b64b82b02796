"""The one table of design numbers for the calf-integrated arm, each with unit and source.

Everything the generator, the solvers and the tests need about the modified Go2 comes from here;
nothing else in the package types a link length, stroke or mass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Param", "PARAMETERS", "param", "param_lookup", "parameter_table", "SIDES", "SIDE_PREFIX",
           "side_prefix"]


@dataclass(frozen=True)
class Param:
    """One design number: its value in SI units, the unit, and where it comes from."""

    name: str
    value: float
    unit: str
    source: str


_DEG = math.pi / 180.0

PARAMETERS: tuple[Param, ...] = (
    # --- joints named by the paper (Section III, "Joint configuration")
    Param("slide_stroke_m", 0.105, "m", "paper Sec. III: q1 prismatic slider, 0.105 m stroke"),
    Param("gripper_opening_max_m", 0.04, "m",
          "paper Sec. III: parallel-jaw gripper q4 opens to 4 cm (two fingers, 0.02 m travel each)"),
    Param("knee_stop_deg", 8.0, "deg",
          "paper Sec. III 'Locomotion trade-off': knee stops 8 deg short of full fold"),
    # --- the standing stance the arm is designed around (stock Go2 SRDF 'standing' state)
    Param("stance_hip_rad", 0.068, "rad", "example-robot-data go2.srdf, group_state 'standing'"),
    Param("stance_thigh_rad", 0.785, "rad", "example-robot-data go2.srdf, group_state 'standing'"),
    Param("stance_calf_rad", -1.44, "rad", "example-robot-data go2.srdf, group_state 'standing'"),
    # --- where the arm sits on the calf (calf frame: z from foot to knee, y lateral)
    Param("arm_base_along_calf_m", 0.0112, "m",
          "design: slider origin this far below the knee along the calf so the arm base is "
          "0.18 m above the floor in stance (paper Sec. III: 0.18 m vs 0.36 m for a trunk mount)"),
    Param("arm_base_inboard_m", 0.035, "m",
          "design: rail on the calf's inner face (calf half-width 0.017 m + housing); moves the "
          "yaw axis toward the centreline so left and right workspaces overlap at y = 0"),
    Param("arm_base_forward_m", 0.0, "m", "design: rail on the calf axis in the sagittal plane"),
    # --- link offsets from the pitch axis to the pinch point
    Param("pitch_to_yaw_m", 0.020, "m",
          "design: yaw servo hangs 20 mm below the pitch axis (servo horn to horn, XL430 size)"),
    Param("yaw_to_pinch_reach_m", 0.150, "m",
          "design: horizontal distance yaw axis -> pinch point; >= 0.153 m - inboard offset so the "
          "pinch point crosses y = 0 (geometry.md), and sqrt(reach^2 + drop^2) = 0.16 m gives the "
          "paper's 0.34 m top (0.18 m base + 0.16 m)"),
    Param("finger_drop_m", 0.035, "m",
          "design: pinch point 35 mm below the gripper body axis (finger length 45 mm, pinch at "
          "the pad centre); with pitch_to_yaw sets the drop of 0.055 m"),
    # --- joint ranges chosen for the paper's Fig. 3 band (0.01 m .. 0.34 m)
    Param("pitch_up_limit_rad", -115.0 * _DEG, "rad",
          "design: pitch up to 115 deg so the pinch point can stand straight above the pitch axis "
          "(needs 90 deg + atan(0.055/0.150) = 110.1 deg)"),
    Param("pitch_down_limit_rad", 13.0 * _DEG, "rad",
          "design: 13 deg down at full stroke puts the pinch point 0.01 m above the floor"),
    Param("yaw_limit_rad", 90.0 * _DEG, "rad",
          "design: +-90 deg; more would swing the pitched-up arm backwards below the floor"),
    Param("hold_pitch_rad", 0.0, "rad",
          "design: hold pose, slider retracted, gripper level (yaw axis vertical), clear of leg "
          "and floor"),
    Param("hold_yaw_rad", 0.0, "rad", "design: hold pose, gripper pointing forward"),
    # --- actuator limits (datasheets)
    Param("slide_effort_n", 60.0, "N",
          "NEMA 8 lead-screw stepper, 2 mm lead: ~0.02 N m holding torque -> ~60 N thrust"),
    Param("slide_velocity_m_s", 0.05, "m/s", "NEMA 8, 2 mm lead at 1500 rpm"),
    Param("servo_effort_nm", 1.5, "N m", "ROBOTIS XL430-W250 stall torque 1.5 N m at 12 V"),
    Param("servo_velocity_rad_s", 6.1, "rad/s", "ROBOTIS XL430-W250 no-load 57 rpm"),
    Param("gripper_effort_n", 20.0, "N", "XL330 servo on a rack, ~20 N pinch (assumption)"),
    Param("gripper_velocity_m_s", 0.05, "m/s", "assumption: 0.4 s full open/close"),
    # --- masses of the new parts (datasheets or stated assumptions)
    Param("stepper_mass_kg", 0.080, "kg",
          "NEMA 8 (20 x 20 x 38 mm) stepper with integrated lead screw, typical datasheet 60-90 g"),
    Param("rail_housing_mass_kg", 0.060, "kg",
          "assumption: MGN7 rail 130 mm (~30 g) + printed/CF housing (~30 g)"),
    Param("carriage_mass_kg", 0.020, "kg", "MGN7H carriage ~15 g + lead nut"),
    Param("servo_mass_kg", 0.0572, "kg", "ROBOTIS XL430-W250 datasheet: 57.2 g"),
    Param("gripper_body_mass_kg", 0.045, "kg",
          "assumption: XL330-M288 servo (18 g) + rack + 150 mm CF arm tube and bracket"),
    Param("finger_mass_kg", 0.008, "kg", "assumption: printed finger with rubber pad, 8 g"),
    # --- primitive sizes used for inertia, visual and collision geometry
    Param("housing_x_m", 0.026, "m", "design: housing 26 mm deep (stepper 20 mm + wall)"),
    Param("housing_y_m", 0.018, "m", "design: housing 18 mm wide on the calf's inner face"),
    Param("housing_z_m", 0.130, "m", "design: housing 130 mm long (105 mm stroke + carriage)"),
    Param("servo_x_m", 0.0285, "m", "ROBOTIS XL430-W250 datasheet: 28.5 x 34 x 46.5 mm"),
    Param("servo_y_m", 0.034, "m", "ROBOTIS XL430-W250 datasheet"),
    Param("servo_z_m", 0.0465, "m", "ROBOTIS XL430-W250 datasheet"),
    Param("gripper_tube_radius_m", 0.008, "m", "design: 16 mm CF tube from yaw axis to the fingers"),
    Param("finger_x_m", 0.012, "m", "design: finger 12 mm deep"),
    Param("finger_y_m", 0.006, "m", "design: finger 6 mm thick"),
    Param("finger_z_m", 0.045, "m", "design: finger 45 mm long"),
)

_BY_NAME = {p.name: p for p in PARAMETERS}

SIDES: tuple[str, str] = ("left", "right")
SIDE_PREFIX = {"left": "FL", "right": "FR"}


def param(name: str) -> float:
    """Value (SI units) of a design parameter; KeyError lists the known names."""
    try:
        return _BY_NAME[name].value
    except KeyError:
        raise KeyError(f"unknown design parameter {name!r}; known: {sorted(_BY_NAME)}") from None


def param_lookup(overrides: dict[str, float] | None = None):
    """A `param`-like getter that reads `overrides` first (design variants), the table otherwise.

    The table itself never changes; unknown names or non-finite values raise CalfarmError.
    """
    from .errors import CalfarmError

    over = dict(overrides or {})
    for name, value in over.items():
        if name not in _BY_NAME:
            raise CalfarmError(f"unknown design parameter {name!r}; known: {sorted(_BY_NAME)}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise CalfarmError(f"design parameter {name!r} needs a finite number, got {value!r}")
    if not over:
        return param
    return lambda name: float(over[name]) if name in over else param(name)


def side_prefix(side: str) -> str:
    """'left' -> 'FL', 'right' -> 'FR'; anything else raises ValueError naming the valid sides."""
    if not isinstance(side, str) or side not in SIDE_PREFIX:
        raise ValueError(f"side must be one of {list(SIDES)}, got {side!r}")
    return SIDE_PREFIX[side]


def parameter_table() -> list[dict]:
    """The table as rows (name, value, unit, source) for `calfarm info` and the docs."""
    return [dict(name=p.name, value=p.value, unit=p.unit, source=p.source) for p in PARAMETERS]
