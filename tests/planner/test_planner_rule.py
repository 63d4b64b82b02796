"""RulePlanner decisions from flags, the library, templates and the world state (no simulator)."""

import pytest

from calfarm_kin.errors import CalfarmError
from calfarm_kin.planner import (
    ABORT_SKILL,
    DONE_SKILL,
    FlagSpec,
    Rule,
    RulePlanner,
    SkillLibrary,
    SkillSpec,
    TaskTemplate,
    WorldState,
    match_template,
    templates,
)


def _decide(name, **flags):
    t = templates()[name]
    ws = WorldState(list(t.flags))
    ws.observe(flags, None, 0.0)
    return RulePlanner(t).plan(t.instruction, ws)


def test_lift_order_emerges_from_the_flags():
    assert _decide("lift", box_detected=True).skill == "dual_grasp"
    assert _decide("lift", box_detected=True, box_held=True).skill == "dual_lift"
    assert _decide("lift", box_detected=True, box_held=True, box_lifted=True).skill == DONE_SKILL
    assert _decide("lift").skill == ABORT_SKILL


def test_a_flag_that_flips_back_makes_the_planner_pick_the_skill_again():
    t = templates()["lift"]
    planner, ws = RulePlanner(t), WorldState(list(t.flags))
    picked = []
    # the box is grasped, lifted, then slips out of both grippers: grasp again, lift again
    for flags in (
        {"box_detected": True},
        {"box_detected": True, "box_held": True},
        {"box_detected": True, "box_held": False, "box_lifted": False},
        {"box_detected": True, "box_held": True},
        {"box_detected": True, "box_held": True, "box_lifted": True},
    ):
        ws.observe(flags, None, 0.0)
        picked.append(planner.plan(t.instruction, ws).skill)
    assert picked == ["dual_grasp", "dual_lift", "dual_grasp", "dual_lift", DONE_SKILL]


def test_handover_reorders_when_the_object_is_lost_midway():
    assert _decide("handover", object_detected=True).skill == "grasp_left"
    assert (
        _decide("handover", object_detected=True, object_in_left=True, object_lifted=True).skill
        == "hand_over_left_to_right"
    )
    assert (
        _decide("handover", object_detected=True, object_in_right=True, object_lifted=True).skill
        == "place_right"
    )
    # dropped during the transfer: back to the left grasp, not on to place
    assert _decide("handover", object_detected=True).skill == "grasp_left"
    assert _decide("handover", object_detected=True, object_placed=True).skill == DONE_SKILL


def test_ground_grasp_picks_the_arm_on_the_object_side_and_retries():
    assert _decide("grasp", object_detected=True, object_on_left=True).skill == "grasp_left"
    assert _decide("grasp", object_detected=True).skill == "grasp_right"
    assert _decide("grasp", object_detected=True, object_held=True).skill == "grasp_right"
    assert (
        _decide("grasp", object_detected=True, object_held=True, object_lifted=True).skill
        == DONE_SKILL
    )
    d = _decide("grasp")
    assert d.skill == ABORT_SKILL and "not in view" in d.reasoning


def test_decision_to_dict_is_json_safe():
    import json

    d = _decide("lift", box_detected=True).to_dict()
    assert json.loads(json.dumps(d)) == d
    assert set(d) >= {"skill", "reasoning", "flags"}


def test_instructions_select_templates():
    assert match_template("Lift the box with both arms.").name == "lift"
    assert match_template("hand the object from the left gripper to the right").name == "handover"
    assert match_template("pick up the object from the ground").name == "grasp"
    with pytest.raises(CalfarmError, match="known instructions"):
        match_template("make me a sandwich")
    with pytest.raises(CalfarmError):
        match_template("  ")


def test_library_and_template_reject_bad_definitions():
    lib = SkillLibrary([SkillSpec("wave", "Wave the left arm.", ("left",), {})])
    assert lib.names == [DONE_SKILL, ABORT_SKILL, "wave"]
    with pytest.raises(CalfarmError, match="already registered"):
        lib.register(SkillSpec("wave", "Again.", (), {}))
    with pytest.raises(CalfarmError, match="unknown skill"):
        lib.get("jump")
    with pytest.raises(CalfarmError, match="snake_case"):
        SkillSpec("Wave Arm", "x", (), {})
    with pytest.raises(CalfarmError, match="arms"):
        SkillSpec("wave", "x", ("middle",), {})
    with pytest.raises(CalfarmError, match="one non-empty line"):
        SkillSpec("wave", "two\nlines", (), {})
    flags = (FlagSpec("waved", "the arm waved"),)
    skills = (SkillSpec("wave", "Wave.", ("left",), {"waved": True}),)
    with pytest.raises(CalfarmError, match="unknown skill"):
        TaskTemplate(
            "t",
            "wave",
            (("wave",),),
            flags,
            skills,
            (Rule("dance", {}, "x"),),
            bind=lambda *a, **k: None,
        )
    with pytest.raises(CalfarmError, match="unknown flags"):
        TaskTemplate(
            "t",
            "wave",
            (("wave",),),
            flags,
            skills,
            (Rule("wave", {"door_open": False}, "x"),),
            bind=lambda *a, **k: None,
        )


def test_world_state_measured_flags_are_not_overridden_by_the_planner():
    ws = WorldState([FlagSpec("box_held", "held"), FlagSpec("box_tilted", "tilted", "planner")])
    ws.observe({"box_held": True, "box_tilted": True, "unknown": True}, None, 1.0)
    assert ws.flags == {"box_held": True, "box_tilted": False}
    ws.apply_planner_flags({"box_held": False, "box_tilted": True})
    assert ws.flags == {"box_held": True, "box_tilted": True}
    ws.record("dual_grasp", succeeded=True, t_s=1.0, duration_s=3.2)
    assert ws.to_dict()["history"][0]["skill"] == "dual_grasp"
    with pytest.raises(CalfarmError, match="duplicate"):
        WorldState([FlagSpec("a", "x"), FlagSpec("a", "y")])


def test_a_skill_that_keeps_failing_from_the_same_state_ends_in_abort():
    t = templates()["handover"]
    planner, ws = RulePlanner(t, max_failures=3), WorldState(list(t.flags))
    ws.observe({"object_detected": True}, None, 0.0)
    picks = []
    for _ in range(4):
        d = planner.plan(t.instruction, ws)
        picks.append(d.skill)
        if d.skill == "grasp_left":
            ws.record("grasp_left", succeeded=False, t_s=0.0, duration_s=4.0, note="Approach")
    assert picks == ["grasp_left"] * 3 + [ABORT_SKILL]
    assert "failed 3 times in a row" in d.reasoning
    ws.record("grasp_left", succeeded=True, t_s=0.0, duration_s=4.0)  # a success resets it
    assert planner.plan(t.instruction, ws).skill == "grasp_left"
