"""The cabinet task's numbers (layout, door, basket, stances, motions), with unit and source."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from calfarm_kin.quantities import quantity, register_table, replace_checked

__all__ = ["CabinetConfig", "default_config", "cabinet_config"]


@register_table("task.cabinet")
@dataclass(frozen=True)
class CabinetConfig:
    """The cabinet's layout and build, the basket, and the stances and motions of its skills."""

    cabinet_distance_min_m: float = quantity(
        1.5,
        "m",
        "issue 14: the cabinet stands 1.5-3 m from the robot's start (random layout)",
    )
    cabinet_distance_max_m: float = quantity(3.0, "m", "issue 14: ... up to 3 m")
    cabinet_inner_width_m: float = quantity(
        0.09,
        "m",
        "design: interior 9 cm wide: the 5 cm basket with 2 cm to spare on each side; the"
        " door (9 + 2 x 0.5 cm walls = 10 cm) then sweeps clear of the right front leg "
        "while its handle stays in the right arm's planted reach (a 14 cm door hit the "
        "leg at 58 deg)",
    )
    cabinet_inner_depth_m: float = quantity(
        0.14,
        "m",
        "design: interior depth (basket 5 cm + margin)",
    )
    cabinet_inner_height_m: float = quantity(
        0.185,
        "m",
        "design: interior height: the left gripper (its top ~4.5 cm above the pinch, 12.5"
        " cm up while inserting) clears the roof by 1.5 cm, and the trunk's underside "
        "(0.23 m up at its nose) the roof's top by 3 cm at the door stance: at 2 cm a "
        "pitching step back caught the roof's edge and the robot fell (1 run in 35)",
    )
    cabinet_wall_m: float = quantity(0.005, "m", "design: panel thickness of the carcass")
    cabinet_marker_radius_m: float = quantity(
        0.02,
        "m",
        "design: red spheres on the roof's front corners: ~3 px across from 3 m in the "
        "320 x 240 head camera, above the 3-pixel detection floor",
    )
    cabinet_roof_half_width_m: float = quantity(
        0.11,
        "m",
        "design: the top overhangs the 10 cm carcass to 22 cm so that its two corner "
        "markers, 18 cm apart, stay two regions (14 px apart) from 3 m and give the "
        "cabinet's yaw",
    )
    cabinet_marker_x_m: float = quantity(
        0.03,
        "m",
        "design: roof markers 3 cm behind the door's face",
    )
    door_range_deg: float = quantity(
        95.0,
        "deg",
        "design: the hinge's stop, as a standard 95 deg concealed cabinet hinge: a door "
        "swung further comes within the right front foot's 2.2 cm sphere at the door "
        "stance",
    )
    door_damping_nms_rad: float = quantity(
        0.05,
        "N m s/rad",
        "assumption: a soft-close hinge: 0.05 N m at 1 rad/s, 0.4 N at the handle (12.6 cm)",
    )
    door_frictionloss_nm: float = quantity(
        0.02,
        "N m",
        "design: a vertical hinge carries no gravity torque, so a small dry friction "
        "(0.16 N at the handle) keeps the door where it is left, as a real door stays",
    )
    door_mass_kg: float = quantity(0.15, "kg", "assumption: a 14 x 21 cm, 1 cm plywood panel")
    door_handle_along_m: float = quantity(
        0.065,
        "m",
        "design: handle 6.5 cm from the hinge along the door and ...",
    )
    door_handle_out_m: float = quantity(
        0.035,
        "m",
        "design: ... 3.5 cm out from its face on a bracket: with these the handle's arc, "
        "0-85 deg, stays in the right arm's planted reach from one stance, the door's "
        "sweep 3.5 cm clear of the right front foot and calf (search over stances, "
        "closed-form IK, 5 deg steps; `standoff_door_*`)",
    )
    door_handle_z_m: float = quantity(
        0.08,
        "m",
        "design: handle centre 8 cm up: the height where that reach band is widest",
    )
    door_inner_marker_along_m: float = quantity(
        0.085,
        "m",
        "design: a red dot on the door's inner face 8.5 cm from the hinge and ...",
    )
    door_inner_marker_z_m: float = quantity(
        0.15,
        "m",
        "design: ... 15 cm up: hidden while the door is shut, seen once it is open (the "
        "handle then faces away behind the door); its place on its arc gives the angle",
    )
    door_open_deg: float = quantity(60.0, "deg", "issue 14: success needs the door open >= 60 deg")
    door_pull_deg: float = quantity(
        92.0,
        "deg",
        "design: the pull's goal along the arc, 3 deg short of the hinge's stop: below "
        "~90 deg the open door's free edge leans into the opening the basket is walked in"
        " through",
    )
    door_pull_s: float = quantity(
        3.0,
        "s",
        "design: the handle's arc is tracked over 3 s (0.07 m/s at the handle)",
    )
    standoff_door_x_m: float = quantity(
        -0.268,
        "m",
        "design: the base stands here in the cabinet frame to open the door (x, and ...; "
        "measured: the head camera looking straight down loses the shut door's handle "
        "behind the panel's top edge from -0.257 m forward, the right arm's pre-grasp "
        "point above it goes out of reach from -0.278 m back: the middle of that window)",
    )
    standoff_door_y_m: float = quantity(0.11, "m", "design: ... y, and ...")
    standoff_door_yaw_rad: float = quantity(
        -0.17453292519943295,
        "rad",
        "design: ... yawed 10 deg right of facing the cabinet: of the stances searched (1"
        " cm, 10 deg grid) the one where the reach and clearance still hold with the base"
        " 1.5 cm off in any direction and 0.03 rad off in yaw",
    )
    basket_place_x_m: float = quantity(
        0.025,
        "m",
        "design: the basket's centre is set down 2.5 cm behind the carcass's front (3.5 "
        "cm behind the door's face, 1.25 cm deeper than `basket_in_cabinet` needs; the "
        "arm's insertion travel sets it) and ...",
    )
    basket_place_y_m: float = quantity(
        0.008,
        "m",
        "design: ... 8 mm left of the cabinet's centreline: 1.5 cm from the open door's "
        "inner face and its red dot on the way in, 1.2 cm from the left wall",
    )
    standoff_place_body_x_m: float = quantity(
        0.265,
        "m",
        "design: to place, the basket's centre ends 0.265 m ahead of the base (5 mm "
        "inside the left arm's far reach 4 cm above the cabinet's floor) and ...",
    )
    standoff_place_body_y_m: float = quantity(
        0.1,
        "m",
        "design: ... 0.10 m to its left: inside the left arm's reach band at 6-11 cm "
        "height; the front feet then stand clear of the cabinet and of the open door",
    )
    place_insert_m: float = quantity(
        0.075,
        "m",
        "design: the planted arm slides the basket this far in, 4 cm above the cabinet's "
        "floor (its reach along x there spans 0.195-0.27 m ahead of the base): from 1.5 "
        "cm outside the door's face",
    )
    place_walk_in_m: float = quantity(
        0.15,
        "m",
        "design: the last walk, slow, with the basket lowered: from 15 cm back, the "
        "carried basket 10 cm clear of the carcass as the body plants (the carry trot "
        "sways +-4 cm)",
    )
    head_tilt_cabinet_rad: float = quantity(
        0.2617993877991494,
        "rad",
        "design: head camera 15 deg down to find and walk to the cabinet: the roof "
        "markers (0.13 m below the camera) are in the 58 deg view from 0.25 m to beyond 3"
        " m",
    )
    basket_half_m: float = quantity(
        0.025,
        "m",
        "design: the basket is a 5 x 5 cm open box (a small basket for a 15 kg robot's arms)",
    )
    basket_height_m: float = quantity(0.04, "m", "design: the basket's walls are 4 cm tall")
    basket_knob_z_m: float = quantity(
        0.08,
        "m",
        "design: the red knob (a vertical capsule, as the grasp marker) 8 cm above the "
        "bottom, on a stem pivoting on the cross bar: the fingertips, 16 mm below the "
        "pinch, stay 16 mm above the bar, clear of its ends with the basket swung 30 deg "
        "(its stop)",
    )
    basket_bail_stiffness_nm_rad: float = quantity(
        0.01,
        "N m/rad",
        "design: the knob's stem pivots on the basket's cross bar (a bail); this spring "
        "keeps the 20 g knob upright while the basket stands (its own tip-over torque "
        "0.003 N m/rad) and leaves the held basket (0.069 N m/rad) within 13 % of level",
    )
    basket_bail_damping_nms_rad: float = quantity(
        0.007,
        "N m s/rad",
        "design: friction in the bail's pivot damps the hanging basket's swing about "
        "critically (0.1 kg, 5 cm below the pivot: 14 rad/s)",
    )
    cabinet_timestep_s: float = quantity(
        0.002,
        "s",
        "design: the cabinet scene steps MuJoCo at 2 ms (the tasks' 4 ms halved): "
        "MuJoCo's soft contacts let a knob held in the pads creep down under the trot's "
        "shaking, less the stiffer the step allows the contact to be",
    )
    carry_pinch_z_m: float = quantity(
        0.18,
        "m",
        "design: the basket is carried with the pinch 18 cm up (its bottom 10 cm): at 13 "
        "cm the swaying basket touched the floor in the trot and was torn out of the pads",
    )
    basket_mass_kg: float = quantity(
        0.1,
        "kg",
        "assumption: 0.1 kg, lighter than the 0.5 kg carry box until the gripper's hold "
        "while walking is fixed (branch carry)",
    )

    # -- the world: perception of the red markers, the carried basket's squeeze
    roof_marker_min_z_m: float = quantity(
        0.20,
        "m",
        "design: red regions above this are the roof markers (0.23 m up), below it the "
        "handle, the door's dot or the basket's knob (carried: 0.17 m)",
    )
    tracker_history: int = quantity(
        5,
        "frames",
        "design: each marker tracker averages its last 5 detections (as the tasks' trackers)",
    )
    tracker_gate_m: float = quantity(
        0.05,
        "m",
        "design: a tracker's gate never narrows below this (it widens with the measured noise)",
    )
    roof_pose_min_detections: int = quantity(
        2,
        "frames",
        "design: the cabinet pose is taken from each roof marker's mean of at least this many "
        "recent detections (one frame's estimate jitters with the trot)",
    )
    roof_pair_tol_m: float = quantity(
        0.03,
        "m",
        "design: the two roof markers' estimates must lie this near their true gap; else "
        "one marker was seen twice or the pair is wrong",
    )
    handle_arc_tol_m: float = quantity(
        0.04,
        "m",
        "design: a region within this of the handle's arc about the hinge is the handle "
        "(the 3 cm handle, seen at its near face, and the cabinet pose's error)",
    )
    handle_arc_front_m: float = quantity(
        0.02,
        "m",
        "design: ... and at most this behind the door's face (the handle stands in front)",
    )
    handle_arc_z_lo_m: float = quantity(
        0.03, "m", "design: ... between this height and ... (the handle centre 8 cm up)"
    )
    handle_arc_z_hi_m: float = quantity(
        0.14, "m", "design: ... this one: below the door's dot at 15 cm"
    )
    inner_arc_tol_m: float = quantity(
        0.03,
        "m",
        "design: a region within this of the inner-face dot's arc about the hinge is the dot",
    )
    inner_arc_front_m: float = quantity(
        0.03, "m", "design: ... at most this behind the door's face ..."
    )
    inner_arc_z_lo_m: float = quantity(
        0.12,
        "m",
        "design: ... and above this (the dot 15 cm up; the standing basket's knob 8 cm)",
    )
    squeeze_ramp_s: float = quantity(
        0.2,
        "s",
        "design: a closed gripper's squeeze ramps in over this: pushed onto a knob still "
        "closing, 20 N per finger slams the light pads and bounces",
    )
    grip_still_m_s: float = quantity(
        0.005,
        "m/s",
        "design: the squeeze starts once the finger moves slower than this (it has stopped "
        "on something)",
    )
    # -- the phases: timeouts, tolerances, motions
    carcass_front_x_m: float = quantity(
        0.01,
        "m",
        "design: the carcass's front stands 1 cm behind the door's face (the cabinet "
        "frame's x = 0), the 1 cm door panel's thickness",
    )
    placed_knob_max_z_m: float = quantity(
        0.12,
        "m",
        "design: the flag basket_placed needs the knob below this (resting: 8.5 cm up; "
        "carried: 17 cm)",
    )
    door_stance_tol_m: float = quantity(
        0.004, "m", "design: Walk-to-door plants within this of the door stance (its window: 2 cm)"
    )
    door_release_rise_m: float = quantity(
        0.05, "m", "design: Release lifts the right gripper this far up off the handle ..."
    )
    door_release_away_m: float = quantity(
        0.03, "m", "design: ... and this far out along the open door's outer normal"
    )
    step_back_m: float = quantity(
        0.10,
        "m",
        "design: Step-back backs the body this far before the right arm folds: its hold "
        "pose at the door stance lies in the open door's panel",
    )
    step_back_clear_m: float = quantity(
        0.1,
        "m",
        "design: the Clear-door / Back-out stance is this much further back than the "
        "Walk-to-cabinet one: the carried basket passes 15 cm clear of the carcass's front",
    )
    lower_clear_m: float = quantity(
        0.04,
        "m",
        "design: the basket is lowered, inserted, with its bottom this far above the "
        "cabinet's floor",
    )
    walk_in_tol_m: float = quantity(
        0.004, "m", "design: Walk-in plants within this: the insertion ends 5 mm inside the reach"
    )
    insert_s: float = quantity(1.5, "s", "design: Insert slides the basket in over at least this")
    set_down_s: float = quantity(1.0, "s", "design: Set-down lowers the basket over at least this")
    set_down_above_m: float = quantity(
        0.002, "m", "design: Set-down aims the basket's bottom this far above the floor"
    )
    let_go_away_m: float = quantity(
        0.02, "m", "design: Let-go moves the open left gripper this far out of the cabinet"
    )
    lock_detections: int = quantity(
        3,
        "frames",
        "design: a marker is locked with this many recent full detections (as Search's n_lock)",
    )
    prepare_home_tol_rad: float = quantity(
        1e-3, "rad", "design: Prepare: an arm's command this near the hold pose is home"
    )
    prepare_min_s: float = quantity(
        0.1, "s", "design: Prepare lasts at least this (the walker swap, the first look)"
    )
    prepare_timeout_s: float = quantity(
        4.0, "s", "design: Prepare's folds and the walker swap take ~1 s; 4 s is a failure"
    )
    find_cabinet_timeout_s: float = quantity(
        16.0, "s", "design: Find-cabinet's two sweeps at the far look"
    )
    walk_roof_z_m: float = quantity(
        0.24, "m", "design: where the head looks on the way to a stance: the roof markers' height"
    )
    walk_refine_beyond_m: float = quantity(
        0.75,
        "m",
        "design: farther than this from the roof both markers are in view, and a walk to a "
        "stance refines the cabinet pose from them",
    )
    door_stance_ahead_m: float = quantity(
        0.009,
        "m",
        "design: planted further forward than standoff_door_x_m + this, the shut handle "
        "hides behind the panel's top edge from the head camera",
    )
    door_reach_tol_m: float = quantity(
        0.005,
        "m",
        "design: the door stance reaches the handle's pre-grasp point and its arc within "
        "this IK residual",
    )
    door_reach_samples: int = quantity(
        8, "1", "design: the handle's arc to door_pull_deg is checked at this many angles"
    )
    carry_timeout_s: float = quantity(4.0, "s", "design: Carry's raise takes 0.8-1.6 s")
    carry_raise_s: float = quantity(
        0.8, "s", "design: Carry raises the basket to the carry height over this (smoothstep)"
    )
    carry_settle_tol_m: float = quantity(
        0.01, "m", "design: Carry is done within this of the carry height after the raise ..."
    )
    carry_accept_s: float = quantity(
        1.6, "s", "design: ... or after this within carry_accept_tol_m ..."
    )
    carry_accept_tol_m: float = quantity(
        0.03,
        "m",
        "design: ... of it: a basket already carried may sit just below the carry height",
    )
    find_handle_timeout_s: float = quantity(
        3.0, "s", "design: Find-handle locks the handle in 3 frames at the near look"
    )
    find_handle_reach_tol_m: float = quantity(
        0.008, "m", "design: Find-handle's IK residual to the handle and its pre-grasp point"
    )
    extend_right_extra_s: float = quantity(
        1.5, "s", "design: Extend (right arm, to the handle) times out this long after extend_s"
    )
    extend_right_tol_m: float = quantity(
        0.02, "m", "design: the right pinch this near the pre-grasp point: extended"
    )
    pull_extra_s: float = quantity(2.0, "s", "design: Pull times out this long after door_pull_s")
    pull_follow_m: float = quantity(
        0.015,
        "m",
        "design: the pinch within this of its target on the arc: the arc is followed there",
    )
    pull_give_up_m: float = quantity(
        0.03, "m", "design: ... this far behind it: the arm's reach ends, the pull stops"
    )
    pull_open_margin_deg: float = quantity(
        5.0, "deg", "design: Pull succeeds once the arc was followed past door_open_deg + this"
    )
    move_duration_s: float = quantity(
        1.2, "s", "design: a straight move of the held basket takes at least this by default"
    )
    move_extra_s: float = quantity(
        2.0, "s", "design: a straight move of the held basket times out this long after it"
    )
    move_speed_margin: float = quantity(
        1.25,
        "1",
        "design: a move takes at least this x the arm's joint-speed time: a line faster than "
        "the 0.05 m/s slider bent down 4 cm as the pitch joint ran ahead",
    )
    move_tol_m: float = quantity(0.012, "m", "design: the pinch this near the point: arrived")
    move_rest_wait_s: float = quantity(
        0.5, "s", "design: a move `onto` something may end resting above its point after this ..."
    )
    move_rest_above_m: float = quantity(
        0.02, "m", "design: ... at most this far above it (a basket set down stops the pinch)"
    )


def default_config(**overrides: Any) -> CabinetConfig:
    """The cabinet task's numbers, with `overrides` (field=value, checked)."""
    return replace_checked(CabinetConfig(), **overrides) if overrides else CabinetConfig()


@lru_cache(maxsize=1)
def cabinet_config() -> CabinetConfig:
    """The numbers the cabinet's scene, skills and flags read today (the defaults)."""
    return CabinetConfig()
