"""The planner's control loop: one instruction, queried once per skill boundary, end to end.

`run_instruction` selects the task template from the instruction, sets the task up in MuJoCo,
asks the planner for the flag schema, then loops: observe (flags from perception and joints, the
head-camera frame), query the planner on a background thread while the control loop keeps
ticking the stance controller in real time (the base drift through each query is measured),
run the chosen skill's FSM to Done or Failed, observe again. It stops at `done`, `abort`, a
planner that is unavailable with no fallback, or `max_queries`.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from calfarm_kin.errors import CalfarmError, SimulationError
from calfarm_kin.planner.decision import Planner, PlannerUnavailable
from calfarm_kin.planner.library import ABORT_SKILL, DONE_SKILL, SkillLibrary
from calfarm_kin.planner.template import TaskTemplate, match_template
from calfarm_kin.planner.world_state import WorldState

__all__ = ["RunResult", "run_instruction", "make_planner"]

_HOLD_AFTER_DONE_S = 0.3
# The stance sinks and slides back ~4 mm in its first 2 s on the position actuators (then stays
# within ~1 mm): the robot stands this long before it first looks and asks.
SETTLE_S = 2.0


@dataclass
class RunResult:
    """What one `calfarm run` did (`to_dict()` is the JSON the CLI writes)."""

    success: bool
    instruction: str
    task: str
    planner: str
    queries: int
    trace: list[dict]
    skills_run: list[str]
    motion_time_s: float
    skill_times_s: dict[str, float]
    door_angle_deg: float | None
    basket_in_cabinet: bool | None
    fell: bool
    planner_errors: int
    stop_reason: str
    flag_schema: list[dict]
    setup_errors: list[str]
    max_query_base_drift_m: float
    base_drift_m: float
    all_feet_in_contact: bool
    sim_time_s: float
    wall_time_s: float
    seed: int | None
    details: dict = field(default_factory=dict)
    images: list = field(default_factory=list, repr=False)  # head-camera frame per trace step

    def to_dict(self) -> dict:
        out = {k: v for k, v in self.__dict__.items() if k != "images"}
        return _json_safe(out)


def _json_safe(x):
    if isinstance(x, dict):
        return {str(k): _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, float)):
        return float(x)
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer, int)):
        return int(x)
    return x


def make_planner(
    kind: str,
    template: TaskTemplate,
    *,
    base_url: str | None = None,
    model: str | None = None,
    fallback: bool = True,
    **chat_options,
) -> Planner:
    """'rule' or 'chat' (an OpenAI-compatible endpoint; falls back to the rule planner)."""
    from calfarm_kin.planner.rule import RulePlanner

    if kind == "rule":
        return RulePlanner(template)
    if kind == "chat":
        from calfarm_kin.planner.chat import ChatPlanner

        if not base_url or not model:
            raise CalfarmError(
                "the chat planner needs base_url (e.g. http://127.0.0.1:8000/v1) and model"
            )
        return ChatPlanner(
            template.library(),
            base_url=base_url,
            model=model,
            measured_flags=list(template.flags),
            fallback=RulePlanner(template) if fallback else None,
            **chat_options,
        )
    raise CalfarmError(f"planner must be 'rule' or 'chat', got {kind!r}")


class _Clock:
    """Ticks the stance controller while a background query runs, in real time, and measures
    how far the base moves meanwhile."""

    def __init__(self, task, realtime: bool):
        self.task, self.realtime = task, realtime

    def hold_until(self, future, poll_s: float = 0.002) -> tuple[float, float]:
        w = self.task.world
        ref = w.sim.base_position()
        drift = 0.0
        sim0, wall0 = w.sim.time_s, time.perf_counter()
        while not future.done():
            if not self.realtime or w.sim.time_s - sim0 < time.perf_counter() - wall0:
                w.step()
                drift = max(drift, float(np.linalg.norm(w.sim.base_position() - ref)))
            else:
                time.sleep(poll_s)
        return drift, w.sim.time_s - sim0


def _query(pool, clock, planner: Planner, instruction: str, ws: WorldState):
    wall0 = time.perf_counter()
    fut = pool.submit(planner.plan, instruction, ws)
    drift, sim_s = clock.hold_until(fut)
    latency = time.perf_counter() - wall0
    try:
        return fut.result(), None, latency, drift, sim_s
    except PlannerUnavailable as exc:
        return None, exc, latency, drift, sim_s
    except Exception as exc:  # a planner bug must stop the run with its reason, not crash it
        why = f"the {planner.name} planner raised {type(exc).__name__}: {exc}"
        return None, PlannerUnavailable(why, [why]), latency, drift, sim_s


def _run_skill(task, library: SkillLibrary, name: str, ws: WorldState, max_s: float):
    """Run one skill's FSM to Done/Failed (or max_s); (succeeded, duration, note, diverged):
    a diverged simulation ends the skill with the simulator's message as the note."""
    from calfarm_kin.skills.fsm import SkillRunner

    spec = library.get(name)
    unmet = {k: v for k, v in spec.requires.items() if ws.flags.get(k, False) != v}
    if unmet:
        return False, 0.0, f"not run: needs {unmet}", False
    w = task.world
    runner = SkillRunner(task.build_skill(name))
    t0 = w.t
    try:
        while not runner.finished and w.t - t0 < max_s and not w.viewer_closed():
            runner.tick(w.t)
            w.step()
    except SimulationError as exc:
        return False, w.t - t0, f"simulation diverged: {exc}", True
    note = None
    if not runner.succeeded:
        note = (
            f"failed in {runner.failed_phase}" if runner.finished else f"stopped after {max_s:g} s"
        )
    return runner.succeeded, w.t - t0, note, False


def _disturb(task, kind: str | None, skill: str, index: int) -> dict | None:
    """Apply the task's disturbance `kind` (if any) after skill run `index` if it applies."""
    if kind is None or not task.disturb(kind, skill, index):
        return None
    return {"kind": kind, "after_skill": skill, "after_run": index, "t_s": round(task.world.t, 3)}


def run_instruction(
    robot,
    instruction: str,
    *,
    planner: str | Planner = "rule",
    seed: int | None = None,
    video=None,
    config=None,
    max_queries: int = 12,
    max_skill_s: float | None = None,
    realtime_queries: bool = True,
    planner_options: dict | None = None,
    after_skill=None,
    settle_s: float = SETTLE_S,
    placement=None,
    disturb: str | None = None,
) -> RunResult:
    """Drive the task an instruction names, end to end, with a rule or chat planner.

    `after_skill(task, skill_name, index)` is called after each skill ran, before the robot
    observes again: the place for a disturbance (a door pushed shut, an object knocked loose)
    that the planner must then recover from; `disturb` names one the task applies itself, once
    (today's tasks: 'drop', the object falls out of the grippers after the first skill that
    left it held). `placement` (a `scene.Placement`) overrides the seeded random one."""
    from calfarm_kin.skills.config import TaskConfig
    from calfarm_kin.skills.scene import random_placement

    if max_queries < 1:
        raise CalfarmError(f"max_queries must be >= 1, got {max_queries}")
    template = match_template(instruction)
    cfg = config if config is not None else TaskConfig()
    max_skill_s = cfg.max_time_s if max_skill_s is None else float(max_skill_s)
    if isinstance(planner, str):
        planner_obj = make_planner(planner, template, **(planner_options or {}))
    else:
        planner_obj = planner
    rng = np.random.default_rng(seed)
    scene_task = template.name
    if placement is None and template.draw_placement is not None:
        placement = template.draw_placement(rng, robot)
    if placement is None:
        # the stance templates start with the object within reach: their flags are read from
        # the planted stance's camera (walking to a far object is the skills' own, issue 13)
        placement = random_placement(scene_task, rng, robot, near=True)
    wall0 = time.perf_counter()
    task = template.bind(robot, placement, config=cfg, rng=rng, video=video)
    library = template.library()
    trace, images, skills_run, skill_times = [], [], [], {}
    n_errors, stop_reason = 0, "max_queries reached"
    disturbance = None
    planner_said_done = False
    max_drift = 0.0
    try:
        kinds = tuple(getattr(task, "DISTURBANCES", ()))
        if disturb is not None and disturb not in kinds:
            raise CalfarmError(
                f"disturb must be one of {kinds} for task {template.name!r}, got {disturb!r}"
            )
        for _ in range(int(round(settle_s / task.world.dt))):
            task.world.step()
        flags0, image0 = task.observe()
        try:
            schema = planner_obj.setup(instruction, image0)
            setup_errors = list(getattr(planner_obj, "setup_errors", []))
        except PlannerUnavailable as exc:
            schema, setup_errors = list(template.flags), list(exc.errors)
            stop_reason = f"planner unavailable: {exc.reason}"
        n_errors += len(setup_errors)
        ws = WorldState(schema)
        ws.observe(flags0, image0, task.world.t)
        clock = _Clock(task, realtime_queries)
        with ThreadPoolExecutor(max_workers=1, thread_name_prefix="planner") as pool:
            for _ in range(max_queries if not stop_reason.startswith("planner") else 0):
                flags_before, t_q = ws.snapshot(), task.world.t
                images.append(ws.image)
                decision, failure, latency, drift, sim_s = _query(
                    pool, clock, planner_obj, instruction, ws
                )
                max_drift = max(max_drift, drift)
                entry = {
                    "t_s": round(t_q, 3),
                    "latency_s": round(latency, 3),
                    "flags_before": flags_before,
                    "query_base_drift_m": drift,
                    "query_sim_s": round(sim_s, 3),
                }
                if decision is None:
                    n_errors += len(failure.errors)
                    entry.update(
                        flags_after=ws.snapshot(),
                        skill=None,
                        reasoning=None,
                        error="; ".join(failure.errors) or failure.reason,
                        source=planner_obj.name,
                        planner_flags=None,
                        skill_ok=None,
                    )
                    trace.append(entry)
                    stop_reason = f"planner unavailable: {failure.reason}"
                    break
                n_errors += len(decision.errors)
                ws.apply_planner_flags(decision.flags)
                entry.update(
                    skill=decision.skill,
                    reasoning=decision.reasoning,
                    error="; ".join(decision.errors) or None,
                    source=decision.source,
                    planner_flags=dict(decision.flags),
                )
                if decision.skill in (DONE_SKILL, ABORT_SKILL):
                    entry.update(flags_after=ws.snapshot(), skill_ok=None)
                    trace.append(entry)
                    planner_said_done = decision.skill == DONE_SKILL
                    stop_reason = decision.skill + ": " + decision.reasoning
                    break
                ok, dur, note, diverged = _run_skill(task, library, decision.skill, ws, max_skill_s)
                skills_run.append(decision.skill)
                skill_times[decision.skill] = skill_times.get(decision.skill, 0.0) + dur
                ws.record(decision.skill, succeeded=ok, t_s=t_q, duration_s=dur, note=note)
                if diverged:  # the run ends, says so, and is not a success
                    entry.update(flags_after=ws.snapshot(), skill_ok=False, skill_note=note)
                    trace.append(entry)
                    stop_reason = note
                    break
                if after_skill is not None:
                    after_skill(task, decision.skill, len(skills_run) - 1)
                disturbance = disturbance or _disturb(
                    task, disturb, decision.skill, len(skills_run) - 1
                )
                flags, image = task.observe()
                ws.observe(flags, image, task.world.t)
                entry.update(flags_after=ws.snapshot(), skill_ok=ok, skill_note=note)
                trace.append(entry)
        if planner_said_done:
            w = task.world
            for _ in range(int(round(_HOLD_AFTER_DONE_S / w.dt))):
                w.step()
        out = task.outcome()
        stance = task.world.monitor.report(float(task.world.t))
        return RunResult(
            success=bool(out["success"] and planner_said_done),
            instruction=instruction,
            task=template.name,
            planner=planner_obj.name,
            queries=len(trace),
            trace=trace,
            skills_run=skills_run,
            motion_time_s=float(sum(skill_times.values())),
            skill_times_s=skill_times,
            door_angle_deg=out["door_angle_deg"],
            basket_in_cabinet=out["basket_in_cabinet"],
            fell=out["fell"],
            planner_errors=n_errors,
            stop_reason=stop_reason,
            flag_schema=[f.to_dict() for f in schema],
            setup_errors=setup_errors,
            max_query_base_drift_m=max_drift,
            base_drift_m=stance.base_drift_m,
            all_feet_in_contact=stance.all_feet_in_contact,
            sim_time_s=float(task.world.t),
            wall_time_s=time.perf_counter() - wall0,
            seed=seed,
            details={
                **out["details"],
                "history": ws.history,
                "disturbance": disturbance,
                "ground_truth_goal_met": bool(out["success"]),
            },
            images=images,
        )
    finally:
        task.close()
