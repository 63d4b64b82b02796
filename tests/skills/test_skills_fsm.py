"""The FSM framework on toy worlds: order, timeouts, Recover, loss, log times, bad input."""

import math

import pytest

from calfarm_kin.skills import DONE, FAILED, RECOVER, BasePhase, Phase, Skill, SkillRunner


def _run(runner, dt=0.01, t_end=10.0):
    t = 0.0
    while t <= t_end and not runner.finished:
        runner.tick(t)
        t = round(t + dt, 10)
    return runner


def _counter_skill(need, timeouts, recover=None, max_recoveries=2):
    """Phases A, B that succeed after `need[name]` ticks; records entry/exit order."""
    events = []
    ticks = {}

    def mk(name):
        def enter(_t):
            events.append(("enter", name))
            ticks[name] = 0

        def tick(_t):
            ticks[name] += 1

        return Phase(
            name,
            success=lambda _t: ticks[name] >= need[name],
            timeout_s=timeouts[name],
            on_enter=enter,
            on_tick=tick,
            on_exit=lambda _t: events.append(("exit", name)),
        )

    phases = [mk("A"), mk("B"), Phase(DONE, success=lambda _t: True, timeout_s=math.inf)]
    return Skill("toy", phases, recover=recover, max_recoveries=max_recoveries), events, ticks


def test_phases_run_in_order_and_log_times():
    skill, events, _ = _counter_skill({"A": 3, "B": 5}, {"A": 1.0, "B": 1.0})
    r = _run(SkillRunner(skill))
    assert r.succeeded
    assert r.visited() == ["A", "B", DONE]
    assert events == [("enter", "A"), ("exit", "A"), ("enter", "B"), ("exit", "B")]
    times = [tr.t_s for tr in r.log]
    # A succeeds on its 3rd tick (t = 0.02); B is entered then and first ticked at 0.03, so its
    # 5th tick is at 0.07
    assert times == pytest.approx([0.0, 0.02, 0.07])
    assert r.log[1].reason == "A succeeded"


def test_timeout_without_recover_fails_naming_the_phase():
    skill, _, _ = _counter_skill({"A": 1, "B": 10**6}, {"A": 1.0, "B": 0.5})
    r = _run(SkillRunner(skill))
    assert r.state == FAILED and not r.succeeded
    assert r.failed_phase == "B"
    assert "timeout" in r.log[-1].reason
    assert r.log[-1].t_s == pytest.approx(0.5, abs=0.011)


def test_recover_resumes_and_retry_budget_is_bounded():
    resumes = []
    rec_ticks = [0]

    def rec_enter(_t):
        rec_ticks[0] = 0

    def rec_tick(_t):
        rec_ticks[0] += 1

    recover = Phase(
        RECOVER,
        success=lambda _t: rec_ticks[0] >= 2,
        timeout_s=1.0,
        on_enter=rec_enter,
        on_tick=rec_tick,
        resume_to=lambda: resumes.append("A") or "A",
    )
    skill, _, _ = _counter_skill(
        {"A": 1, "B": 10**6}, {"A": 1.0, "B": 0.1}, recover=recover, max_recoveries=2
    )
    r = _run(SkillRunner(skill))
    assert r.state == FAILED
    assert r.recoveries == 2 and len(resumes) == 2
    assert r.visited() == ["A", "B", RECOVER, "A", "B", RECOVER, "A", "B", FAILED]


def test_recover_then_success():
    # B needs more time than its timeout the first time only (the world "improves" after Recover)
    state = {"tries": 0}
    ticks = {"B": 0}

    def b_enter(_t):
        state["tries"] += 1
        ticks["B"] = 0

    def b_tick(_t):
        ticks["B"] += 1

    b = Phase(
        "B",
        success=lambda _t: state["tries"] > 1 and ticks["B"] >= 2,
        timeout_s=0.05,
        on_enter=b_enter,
        on_tick=b_tick,
    )
    recover = Phase(RECOVER, success=lambda _t: True, timeout_s=1.0, resume_to=lambda: "B")
    skill = Skill(
        "retry", [b, Phase(DONE, success=lambda _t: True, timeout_s=math.inf)], recover=recover
    )
    r = _run(SkillRunner(skill))
    assert r.succeeded and r.recoveries == 1
    assert r.visited() == ["B", RECOVER, "B", DONE]


def test_loss_goes_to_recover_before_timeout():
    a = Phase("A", success=lambda _t: False, timeout_s=5.0, lost=lambda t: t > 0.1)
    recover = Phase(RECOVER, success=lambda _t: False, timeout_s=0.2)
    skill = Skill(
        "loss", [a, Phase(DONE, success=lambda _t: True, timeout_s=math.inf)], recover=recover
    )
    r = _run(SkillRunner(skill))
    assert r.visited() == ["A", RECOVER, FAILED]
    assert r.log[1].reason == "A: target lost"
    assert r.log[1].t_s == pytest.approx(0.11, abs=1e-9)
    assert "Recover: timeout" in r.log[2].reason  # Recover timing out fails, no recursion


def test_explicit_next_skips_phases():
    a = Phase("A", success=lambda _t: True, timeout_s=1.0, next=DONE)
    b = Phase("B", success=lambda _t: False, timeout_s=1.0)
    r = _run(SkillRunner(Skill("skip", [a, b, Phase(DONE, lambda _t: True, math.inf)])))
    assert r.visited() == ["A", DONE]
    assert r.phase_log()[1] == {"t_s": 0.0, "from": "A", "to": DONE, "reason": "A succeeded"}


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(phases=[]), "no phases"),
        (dict(phases=[Phase("A", lambda _t: True, 1.0)]), "last phase must be"),
        (
            dict(
                phases=[
                    Phase("A", lambda _t: True, 1.0),
                    Phase("A", lambda _t: True, 1.0),
                    Phase(DONE, lambda _t: True, 1.0),
                ]
            ),
            "duplicate",
        ),
        (
            dict(
                phases=[
                    Phase("A", lambda _t: True, 1.0, next="Z"),
                    Phase(DONE, lambda _t: True, 1.0),
                ]
            ),
            "unknown next",
        ),
        (
            dict(
                phases=[Phase(DONE, lambda _t: True, 1.0)], recover=Phase("X", lambda _t: True, 1.0)
            ),
            "must be named",
        ),
    ],
)
def test_bad_skills_are_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Skill("bad", **kwargs)


@pytest.mark.parametrize("timeout", [0.0, -1.0, float("nan")])
def test_bad_timeouts_are_rejected(timeout):
    with pytest.raises(ValueError, match="timeout_s"):
        Phase("A", lambda _t: True, timeout)


class _CountTo(BasePhase):
    """A phase object holding its own state: succeeds on its n-th tick after each entry."""

    def __init__(self, name, n, timeout_s=1.0):
        self.name, self.n, self.timeout_s, self.ticks, self.entries = name, n, timeout_s, 0, 0

    def on_enter(self, t):
        self.ticks, self.entries = 0, self.entries + 1

    def on_tick(self, t):
        self.ticks += 1

    def success(self, t):
        return self.ticks >= self.n


class _BackTo(BasePhase):
    name, timeout_s = RECOVER, 1.0

    def __init__(self, where):
        self.where = where

    def success(self, t):
        return True

    def resume(self):
        return self.where


def test_phase_objects_keep_their_state_and_resume_where_recover_says():
    a, b = _CountTo("A", 2), _CountTo("B", 10**6, timeout_s=0.05)
    done = _CountTo(DONE, 0, timeout_s=math.inf)
    r = _run(SkillRunner(Skill("objs", [a, b, done], recover=_BackTo("B"), max_recoveries=1)))
    assert r.visited() == ["A", "B", RECOVER, "B", FAILED]
    assert (a.entries, b.entries) == (1, 2)  # Recover resumed at B, not at the first phase
    assert r.log[-1].reason.startswith("B: timeout")


def test_phase_objects_are_checked_when_the_skill_is_built():
    with pytest.raises(ValueError, match="timeout_s"):
        Skill("bad", [_CountTo("A", 1, timeout_s=0.0), _CountTo(DONE, 0)])
