"""ChatPlanner against a real HTTP server on 127.0.0.1 with scripted replies (no simulator)."""

import json
import logging

import numpy as np
import pytest

from calfarm_kin.errors import CalfarmError
from calfarm_kin.planner import (
    MEASURED,
    PLANNER,
    ChatPlanner,
    PlannerUnavailable,
    RulePlanner,
    WorldState,
    templates,
)
from calfarm_kin.planner.testing import ScriptedChatServer, ScriptedReply

KEY = "sk-test-do-not-leak-0123456789"
LIFT = templates()["lift"]


def _decision(skill="dual_grasp", **flags):
    f = {"box_detected": True, "box_held": False, "box_lifted": False, **flags}
    return ScriptedReply(
        json.dumps({"flags": f, "reasoning": f"the box calls for {skill}", "skill": skill})
    )


def _planner(srv, fallback=False, **kw):
    opts = dict(max_attempts=3, retry_wait_s=0.01, timeout_s=5.0)
    opts.update(kw)
    return ChatPlanner(
        LIFT.library(),
        base_url=srv.base_url,
        model="scripted-vlm",
        measured_flags=list(LIFT.flags),
        fallback=RulePlanner(LIFT) if fallback else None,
        **opts,
    )


def _state():
    ws = WorldState(list(LIFT.flags))
    ws.observe({"box_detected": True}, np.full((24, 32, 3), 200, np.uint8), 0.0)
    return ws


@pytest.fixture(autouse=True)
def api_key(monkeypatch):
    monkeypatch.setenv("CALFARM_PLANNER_API_KEY", KEY)


def test_valid_reply_sends_image_schema_and_key_and_returns_the_decision():
    with ScriptedChatServer([_decision("dual_grasp")]) as srv:
        d = _planner(srv).plan("lift the box with both arms", _state())
        req = srv.requests[0]
    assert (d.skill, d.source, d.errors) == ("dual_grasp", "chat", [])
    assert d.reasoning == "the box calls for dual_grasp"
    assert req["path"] == "/v1/chat/completions"
    assert req["headers"]["authorization"] == f"Bearer {KEY}"
    body = req["json"]
    assert body["model"] == "scripted-vlm"
    fmt = body["response_format"]
    assert fmt["type"] == "json_schema"
    schema = fmt["json_schema"]["schema"]
    assert schema["properties"]["skill"]["enum"] == LIFT.library().names
    parts = body["messages"][-1]["content"]
    kinds = [p["type"] for p in parts]
    assert kinds == ["text", "image_url"]
    assert parts[1]["image_url"]["url"].startswith("data:image/png;base64,")
    assert "box_detected = true" in parts[0]["text"]


@pytest.mark.parametrize(
    "bad, expect",
    [
        (ScriptedReply("{'skill': dual_grasp"), "malformed JSON"),
        (ScriptedReply("not json at all"), "malformed JSON"),
        (ScriptedReply(json.dumps({"skill": "dual_grasp"})), "off the schema"),
        (
            ScriptedReply(
                json.dumps(
                    {
                        "flags": {
                            "box_detected": True,
                            "box_held": False,
                            "box_lifted": False,
                            "door_open": True,
                        },
                        "reasoning": "x",
                        "skill": "dual_grasp",
                    }
                )
            ),
            "off the schema",
        ),
        (
            ScriptedReply(
                json.dumps(
                    {
                        "flags": {"box_detected": True, "box_held": False, "box_lifted": False},
                        "reasoning": "x",
                        "skill": "open_the_fridge",
                    }
                )
            ),
            "unknown skill",
        ),
        (ScriptedReply(body="<html>gateway says hi</html>"), "malformed reply"),
        (ScriptedReply(body=json.dumps({"choices": []})), "malformed reply"),
        (ScriptedReply(status=429, headers={"retry-after": "0.05"}), "HTTP 429"),
        (ScriptedReply(status=500), "HTTP 500"),
        (ScriptedReply(_decision().content, delay_s=1.5), "timeout"),
    ],
)
def test_a_bad_attempt_is_recorded_and_retried(bad, expect):
    with ScriptedChatServer([bad, _decision("dual_lift")]) as srv:
        d = _planner(srv, timeout_s=0.5).plan("lift the box with both arms", _state())
    assert d.skill == "dual_lift" and d.source == "chat"
    assert len(d.errors) == 1 and expect in d.errors[0], d.errors


def test_unknown_skill_is_never_returned_and_retries_are_bounded():
    bad = ScriptedReply(
        json.dumps(
            {
                "flags": {"box_detected": True, "box_held": False, "box_lifted": False},
                "reasoning": "x",
                "skill": "fly",
            }
        )
    )
    with ScriptedChatServer([bad]) as srv:
        with pytest.raises(PlannerUnavailable) as exc:
            _planner(srv, max_attempts=3).plan("lift the box with both arms", _state())
        assert len(srv.requests) == 3
    assert len(exc.value.errors) == 3
    assert all("unknown skill 'fly'" in e for e in exc.value.errors)
    assert "3 attempts" in exc.value.reason


def test_after_the_bounded_retries_the_rule_planner_decides():
    with ScriptedChatServer([ScriptedReply(status=500)]) as srv:
        d = _planner(srv, fallback=True, max_attempts=2).plan("lift the box", _state())
        assert len(srv.requests) == 2
    assert d.source == "rule (fallback)" and d.skill == "dual_grasp"
    assert [e.split(":")[1].strip() for e in d.errors] == ["HTTP 500", "HTTP 500"]


def test_the_key_never_reaches_errors_decisions_or_logs(caplog):
    caplog.set_level(logging.DEBUG)
    leaky = ScriptedReply(status=400, echo_auth=True)
    with ScriptedChatServer([leaky, ScriptedReply(status=401, echo_auth=True), _decision()]) as srv:
        p = _planner(srv, max_attempts=3)
        d = p.plan("lift the box with both arms", _state())
        assert KEY in srv.requests[0]["headers"]["authorization"]  # it was sent ...
    assert len(d.errors) == 2 and "Bearer ***" in d.errors[0]
    text = json.dumps(d.to_dict()) + caplog.text + repr(p.__dict__.get("setup_errors"))
    assert KEY not in text  # ... and never recorded


def test_setup_asks_for_the_flag_schema_and_keeps_the_measured_flags():
    reply = {
        "flags": [
            {"name": "box_detected", "description": "box seen"},
            {"name": "box_lifted", "description": "box up"},
            {"name": "box_tilted", "description": "the box hangs tilted"},
        ]
    }
    with ScriptedChatServer([ScriptedReply("```json\n" + json.dumps(reply) + "\n```")]) as srv:
        schema = _planner(srv).setup("lift the box with both arms", None)
        sent = srv.requests[0]["json"]
    src = {f.name: f.source for f in schema}
    assert src == {
        "box_detected": MEASURED,
        "box_lifted": MEASURED,
        "box_tilted": PLANNER,
        "box_held": MEASURED,
    }
    assert sent["response_format"]["json_schema"]["name"] == "world_state_schema"
    ws = WorldState(schema)
    ws.apply_planner_flags({"box_tilted": True, "box_held": True})
    assert ws.flags["box_tilted"] is True and ws.flags["box_held"] is False


def test_setup_failure_falls_back_to_the_template_flags_or_stops():
    with ScriptedChatServer([ScriptedReply("{}")]) as srv:
        p = _planner(srv, fallback=True, max_attempts=2)
        assert [f.name for f in p.setup("lift the box", None)] == [f.name for f in LIFT.flags]
        assert len(p.setup_errors) == 2
        with pytest.raises(PlannerUnavailable):
            _planner(srv, fallback=False, max_attempts=1).setup("lift the box", None)


def test_bad_options_are_clear_errors():
    with pytest.raises(CalfarmError, match="base_url"):
        ChatPlanner(
            LIFT.library(), base_url="127.0.0.1:8000", model="m", measured_flags=list(LIFT.flags)
        )
    with pytest.raises(CalfarmError, match="max_attempts"):
        ChatPlanner(
            LIFT.library(),
            base_url="http://127.0.0.1:1/v1",
            model="m",
            measured_flags=list(LIFT.flags),
            max_attempts=0,
        )
