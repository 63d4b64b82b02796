"""The cabinet template: the rule planner's order emerges from the flags; end-to-end runs (slow)."""

import pytest

from calfarm_kin.planner import ABORT_SKILL, DONE_SKILL, RulePlanner, WorldState, match_template
from calfarm_kin.planner.cabinet_task import CABINET, FLAG_NAMES


def _decide(history=(), **flags):
    ws = WorldState(list(CABINET.flags))
    ws.observe(flags, None, 0.0)
    for skill, ok in history:
        ws.record(skill, succeeded=ok, t_s=0.0, duration_s=1.0)
    return RulePlanner(CABINET).plan(CABINET.instruction, ws)


def test_the_instruction_selects_the_cabinet_template_with_the_papers_flags():
    assert match_template("Place the basket in the cabinet.") is CABINET
    assert tuple(f.name for f in CABINET.flags) == FLAG_NAMES
    assert set(CABINET.library().names) >= {"grasp_basket", "open_door", "place_basket"}


def test_the_papers_order_grasp_open_place_done_emerges_from_the_flags():
    assert _decide(basket_detected=True).skill == "grasp_basket"
    assert _decide(basket_detected=True, basket_held=True).skill == "open_door"
    assert _decide(basket_held=True, door_open=True).skill == "place_basket"
    assert _decide(door_open=True, basket_placed=True).skill == DONE_SKILL


def test_a_door_found_shut_again_is_reopened_and_a_dropped_basket_regrasped():
    opened = [("grasp_basket", True), ("open_door", True)]
    assert _decide(opened, basket_detected=True, basket_held=True).skill == "open_door"
    assert _decide(opened, basket_detected=True, door_open=True).skill == "grasp_basket"


def test_no_basket_in_view_or_repeated_failures_abort_with_a_reason():
    d = _decide()
    assert d.skill == ABORT_SKILL and "neither held nor in view" in d.reasoning
    fails = [("open_door", False)] * 3
    d = _decide(fails, basket_detected=True, basket_held=True)
    assert d.skill == ABORT_SKILL and "open_door failed 3 times" in d.reasoning


def _run(seed, **kw):
    """One run on the simulator's truth: these check the planner's order and recoveries; on
    measured state the cabinet task is below its goal (docs/robot.md)."""
    from calfarm_kin.model.robot import load_robot
    from calfarm_kin.planner.executive import run_instruction
    from calfarm_kin.skills.config import TaskConfig

    return run_instruction(
        load_robot(visual=False),
        "place the basket in the cabinet",
        planner="rule",
        seed=seed,
        realtime_queries=False,
        config=TaskConfig(realism="ideal"),
        **kw,
    )


@pytest.mark.slow
def test_the_cabinet_task_succeeds_end_to_end_in_the_papers_four_queries():
    """Seed 1 (cabinet 2.2 m away): the order grasp, open the door, place, done emerges from
    the flags; the basket ends resting inside, released, the door open past 60 deg, nothing
    fell, and the JSON has every key of the issue with a readable trace."""
    res = _run(1)
    d = res.to_dict()
    for key in (
        "success",
        "instruction",
        "queries",
        "trace",
        "skills_run",
        "motion_time_s",
        "skill_times_s",
        "fell",
        "planner_errors",
    ):
        assert key in d, key
    assert d["success"] and d["details"]["basket_in_cabinet"] and not d["fell"]
    assert d["details"]["door_angle_deg"] >= 60.0
    assert d["skills_run"] == ["grasp_basket", "open_door", "place_basket"]
    assert [s["skill"] for s in d["trace"]] == [*d["skills_run"], DONE_SKILL]
    assert d["queries"] == 4 and d["planner_errors"] == 0
    flags = [s["flags_after"] for s in d["trace"]]
    assert flags[0]["basket_held"] and flags[1]["door_open"] and flags[2]["basket_placed"]
    assert set(d["skill_times_s"]) == set(d["skills_run"])
    for step in d["trace"]:
        assert set(step) >= {"t_s", "latency_s", "flags_before", "flags_after", "skill"}
        assert step["reasoning"]


def test_the_chat_planner_drives_the_cabinet_template_over_http(monkeypatch):
    """The paper's four queries against a scripted endpoint: its skills are offered, an unknown
    skill is refused and retried, the rule planner takes over when the endpoint fails."""
    import json

    import numpy as np

    from calfarm_kin.planner import ChatPlanner
    from calfarm_kin.planner.testing import ScriptedChatServer, ScriptedReply

    monkeypatch.setenv("CALFARM_PLANNER_API_KEY", "sk-test")

    def reply(skill):
        flags = {n: False for n in FLAG_NAMES}
        return ScriptedReply(
            json.dumps({"flags": flags, "reasoning": f"now {skill}", "skill": skill})
        )

    script = [reply("grasp_basket"), reply("open_the_fridge"), reply("open_door"), reply("done")]
    script.append(ScriptedReply(status=500))
    with ScriptedChatServer(script) as srv:
        planner = ChatPlanner(
            CABINET.library(),
            base_url=srv.base_url,
            model="scripted-vlm",
            measured_flags=list(CABINET.flags),
            fallback=RulePlanner(CABINET),
            max_attempts=2,
            retry_wait_s=0.01,
            timeout_s=5.0,
        )
        ws = WorldState(list(CABINET.flags))
        ws.observe({"basket_detected": True}, np.full((24, 32, 3), 90, np.uint8), 0.0)
        picks = [planner.plan(CABINET.instruction, ws) for _ in range(4)]
        schema = srv.requests[0]["json"]["response_format"]["json_schema"]["schema"]
    assert schema["properties"]["skill"]["enum"] == CABINET.library().names
    assert [d.skill for d in picks[:3]] == ["grasp_basket", "open_door", "done"]
    assert picks[1].errors  # the unknown skill was recorded, then retried
    assert picks[3].source.startswith("rule") and picks[3].skill == "grasp_basket"


def test_a_diverged_simulation_ends_the_skill_and_says_so():
    """A skill whose simulation diverges ends there with the simulator's message, flagged so
    that the run stops (not a success, no crash of a campaign's worker)."""
    from types import SimpleNamespace

    from calfarm_kin.errors import SimulationError
    from calfarm_kin.planner.executive import _run_skill
    from calfarm_kin.skills.fsm import DONE, Phase, Skill

    class World:
        t, dt = 0.0, 0.02

        def step(self):
            self.t += self.dt
            if self.t > 0.1:
                raise SimulationError("simulation diverged at t = 0.12 s: body 'basket' moves")

        def viewer_closed(self):
            return False

    w = World()
    skill = Skill("grasp_basket", [Phase("Search", lambda t: False, 5.0), Phase(DONE, bool, 1.0)])
    task = SimpleNamespace(world=w, build_skill=lambda name: skill)
    ws = WorldState(list(CABINET.flags))
    ws.observe({"basket_detected": True}, None, 0.0)  # what grasp_basket requires
    ok, dur, note, diverged = _run_skill(task, CABINET.library(), "grasp_basket", ws, 30.0)
    assert not ok and diverged and dur == pytest.approx(0.12)
    assert note.startswith("simulation diverged") and "'basket'" in note
