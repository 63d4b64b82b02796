"""The planner's control loop: one instruction, queried once per skill boundary, end to end.

`run_instruction` selects the task template from the instruction, sets the task up in MuJoCo,
asks the planner for the flag schema, then steps query by query (`_query_step`): observe (flags
from perception and joints, the head-camera frame), query the planner on a background thread
while the control loop keeps ticking the stance controller in real time (the base drift through
each query is measured), run the chosen skill's FSM to Done or Failed, observe again. It stops at
`done`, `abort`, a planner that is unavailable with no fallback, or `max_queries`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field, fields, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from calfarm_kin.errors import CalfarmError, SimulationError
from calfarm_kin.planner.decision import Decision, Planner, PlannerUnavailable
from calfarm_kin.planner.library import ABORT_SKILL, DONE_SKILL, SkillLibrary
from calfarm_kin.planner.template import BoundTask, TaskTemplate, match_template
from calfarm_kin.planner.world_state import WorldState

if TYPE_CHECKING:
    from calfarm_kin.model.robot import Robot
    from calfarm_kin.skills.config import TaskConfig
    from calfarm_kin.skills.scene import Placement

__all__ = ["RunOptions", "RunResult", "TraceEntry", "run_instruction", "make_planner"]

_HOLD_AFTER_DONE_S = 0.3
# The stance sinks and slides back ~4 mm in its first 2 s on the position actuators (then stays
# within ~1 mm): the robot stands this long before it first looks and asks.
SETTLE_S = 2.0
# outcome() keys that are the run's own fields; any other top-level key goes to `details`
_OUTCOME_FIELDS = ("success", "fell", "details")


@dataclass
class RunOptions:
    """How `run_instruction` runs (the `calfarm run` flags and the test/analysis hooks).

    `after_skill(task, skill_name, index)` is called after each skill ran, before the robot
    observes again: the place for a disturbance (a door pushed shut, an object knocked loose)
    that the planner must then recover from; `disturb` names one the task applies itself, once
    (today's tasks: 'drop', the object falls out of the grippers after the first skill that
    left it held). `placement` (a `scene.Placement`) overrides the seeded random one.
    """

    planner: str | Planner = "rule"
    seed: int | None = None
    video: str | None = None
    config: TaskConfig | None = None
    max_queries: int = 12
    max_skill_s: float | None = None  # default: the task config's max_time_s
    realtime_queries: bool = True
    planner_options: dict[str, Any] | None = None
    after_skill: Callable[..., Any] | None = None
    settle_s: float = SETTLE_S
    placement: Any = None
    disturb: str | None = None


@dataclass
class TraceEntry:
    """One planner query: what the robot saw, what the planner chose, how the skill went.

    `skill_ok` and `skill_note` are about the skill run; no skill ran (done, abort, a planner
    unavailable) when `skill_ok` is None, and `to_dict()` then leaves `skill_note` out.
    """

    t_s: float
    latency_s: float
    flags_before: dict[str, Any]
    query_base_drift_m: float
    query_sim_s: float
    skill: str | None = None
    reasoning: str | None = None
    error: str | None = None
    source: str | None = None
    planner_flags: dict[str, Any] | None = None
    flags_after: dict[str, Any] | None = None
    skill_ok: bool | None = None
    skill_note: str | None = None

    def to_dict(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        if self.skill_ok is None:
            del out["skill_note"]
        safe: dict[str, Any] = _json_safe(out)
        return safe


@dataclass
class RunResult:
    """What one `calfarm run` did (`to_dict()` is the JSON the CLI writes); what only one task
    measures (the cabinet's door angle, the handover's move) is in `details`."""

    success: bool
    instruction: str
    task: str
    planner: str
    queries: int
    trace: list[TraceEntry]
    skills_run: list[str]
    motion_time_s: float
    skill_times_s: dict[str, float]
    fell: bool
    planner_errors: int
    stop_reason: str
    flag_schema: list[dict[str, Any]]
    setup_errors: list[str]
    max_query_base_drift_m: float
    base_drift_m: float
    all_feet_in_contact: bool
    sim_time_s: float
    wall_time_s: float
    seed: int | None
    realism: str = "nominal"  # the state the skills ran on (`TaskConfig.realism`)
    details: dict[str, Any] = field(default_factory=dict)
    images: list[Any] = field(default_factory=list, repr=False)  # head-camera frame per trace step

    def to_dict(self) -> dict[str, Any]:
        out = {k: v for k, v in self.__dict__.items() if k != "images"}
        out["trace"] = [e.to_dict() for e in self.trace]
        safe: dict[str, Any] = _json_safe(out)
        return safe


def _json_safe(x: Any) -> Any:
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
    **chat_options: Any,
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

    def __init__(self, task: BoundTask, realtime: bool) -> None:
        self.task, self.realtime = task, realtime

    def hold_until(self, future: Future[Any], poll_s: float = 0.002) -> tuple[float, float]:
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


def _query(
    pool: ThreadPoolExecutor, clock: _Clock, planner: Planner, instruction: str, ws: WorldState
) -> tuple[Decision | PlannerUnavailable, float, float, float]:
    """Ask the planner on the pool's thread while `clock` ticks the stance: (the decision or
    why there is none, latency [s], base drift [m], stance sim time [s])."""
    wall0 = time.perf_counter()
    if getattr(planner, "in_process", False):
        fut: Future[Decision] = Future()
        try:
            fut.set_result(planner.plan(instruction, ws))
        except Exception as exc:  # handled below as a raising planner
            fut.set_exception(exc)
        drift, sim_s = 0.0, 0.0  # answered within the control tick: the stance did not move
    else:
        fut = pool.submit(planner.plan, instruction, ws)
        drift, sim_s = clock.hold_until(fut)
    latency = time.perf_counter() - wall0
    try:
        return fut.result(), latency, drift, sim_s
    except PlannerUnavailable as exc:
        return exc, latency, drift, sim_s
    except Exception as exc:  # a planner bug must stop the run with its reason, not crash it
        why = f"the {planner.name} planner raised {type(exc).__name__}: {exc}"
        return PlannerUnavailable(why, [why]), latency, drift, sim_s


def _run_skill(
    task: BoundTask, library: SkillLibrary, name: str, ws: WorldState, max_s: float
) -> tuple[bool, float, str | None, bool]:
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


def _disturb(task: BoundTask, kind: str | None, skill: str, index: int) -> dict[str, Any] | None:
    """Apply the task's disturbance `kind` (if any) after skill run `index` if it applies."""
    if kind is None or not task.disturb(kind, skill, index):
        return None
    return {"kind": kind, "after_skill": skill, "after_run": index, "t_s": round(task.world.t, 3)}


@dataclass
class _Run:
    """What one run carries from query to query."""

    task: BoundTask
    template: TaskTemplate
    planner: Planner
    instruction: str
    options: RunOptions
    max_skill_s: float
    library: SkillLibrary
    ws: WorldState = field(init=False)  # made by `_setup` from the planner's flag schema
    schema: list[Any] = field(default_factory=list)
    setup_errors: list[str] = field(default_factory=list)
    trace: list[TraceEntry] = field(default_factory=list)
    images: list[Any] = field(default_factory=list)
    skills_run: list[str] = field(default_factory=list)
    skill_times: dict[str, float] = field(default_factory=dict)
    n_errors: int = 0
    stop_reason: str = "max_queries reached"
    disturbance: dict[str, Any] | None = None
    said_done: bool = False
    max_drift: float = 0.0

    def stop(self, entry: TraceEntry, reason: str) -> bool:
        """Close the trace with `entry` and end the run for `reason` (False: no next query)."""
        entry.flags_after = self.ws.snapshot()
        self.trace.append(entry)
        self.stop_reason = reason
        return False


def run_instruction(
    robot: Robot, instruction: str, options: RunOptions | None = None, **overrides: Any
) -> RunResult:
    """Drive the task an instruction names, end to end, with a rule or chat planner.

    `options` (a `RunOptions`) says how; keyword `overrides` set its fields (e.g. `seed=3`,
    `planner="chat"`, `disturb="drop"`)."""
    from calfarm_kin.skills.config import TaskConfig

    opts = replace(options or RunOptions(), **overrides)
    if opts.max_queries < 1:
        raise CalfarmError(f"max_queries must be >= 1, got {opts.max_queries}")
    template = match_template(instruction)
    cfg = opts.config if opts.config is not None else TaskConfig()
    planner = opts.planner
    if isinstance(planner, str):
        planner = make_planner(planner, template, **(opts.planner_options or {}))
    rng = np.random.default_rng(opts.seed)
    placement = _placement(template, opts.placement, rng, robot)
    wall0 = time.perf_counter()
    task = template.bind(robot, placement, config=cfg, rng=rng, video=opts.video)
    max_skill_s = cfg.max_time_s if opts.max_skill_s is None else float(opts.max_skill_s)
    run = _Run(task, template, planner, instruction, opts, max_skill_s, template.library())
    try:
        _check_disturbance(run)
        _setup(run)
        _query_loop(run)
        return _result(run, wall0)
    finally:
        task.close()


def _placement(
    template: TaskTemplate,
    placement: Placement | None,
    rng: np.random.Generator,
    robot: Robot,
) -> Placement:
    """The given placement, else the template's seeded draw, else the scene's near one."""
    from calfarm_kin.skills.scene import random_placement

    if placement is None and template.draw_placement is not None:
        placement = template.draw_placement(rng, robot)
    if placement is None:
        # the stance templates start with the object within reach: their flags are read from
        # the planted stance's camera (walking to a far object is the skills' own, issue 13)
        placement = random_placement(template.name, rng, robot, near=True)
    return placement


def _check_disturbance(run: _Run) -> None:
    kinds = tuple(getattr(run.task, "DISTURBANCES", ()))
    disturb = run.options.disturb
    if disturb is not None and disturb not in kinds:
        raise CalfarmError(
            f"disturb must be one of {kinds} for task {run.template.name!r}, got {disturb!r}"
        )


def _setup(run: _Run) -> None:
    """Stand `settle_s`, look, and ask the planner for the flag schema (its own, or the
    template's when the planner is unavailable, which then ends the run before any query)."""
    w = run.task.world
    for _ in range(int(round(run.options.settle_s / w.dt))):
        w.step()
    flags0, image0 = run.task.observe()
    try:
        run.schema = run.planner.setup(run.instruction, image0)
        run.setup_errors = list(getattr(run.planner, "setup_errors", []))
    except PlannerUnavailable as exc:
        run.schema, run.setup_errors = list(run.template.flags), list(exc.errors)
        run.stop_reason = f"planner unavailable: {exc.reason}"
    run.n_errors += len(run.setup_errors)
    run.ws = WorldState(run.schema)
    run.ws.observe(flags0, image0, w.t)


def _query_loop(run: _Run) -> None:
    """Query after query until one ends the run or `max_queries` ran; then hold a moment
    after `done` so the outcome is judged on a settled scene."""
    clock = _Clock(run.task, run.options.realtime_queries)
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="planner") as pool:
        n = run.options.max_queries if not run.stop_reason.startswith("planner") else 0
        for _ in range(n):
            if not _query_step(run, pool, clock):
                break
    if run.said_done:
        w = run.task.world
        for _ in range(int(round(_HOLD_AFTER_DONE_S / w.dt))):
            w.step()


def _query_step(run: _Run, pool: ThreadPoolExecutor, clock: _Clock) -> bool:
    """One query and the skill it chose; False when the run ends here."""
    ws = run.ws
    flags_before, t_q = ws.snapshot(), run.task.world.t
    run.images.append(ws.image)
    decision, latency, drift, sim_s = _query(pool, clock, run.planner, run.instruction, ws)
    run.max_drift = max(run.max_drift, drift)
    entry = TraceEntry(
        t_s=round(t_q, 3),
        latency_s=round(latency, 3),
        flags_before=flags_before,
        query_base_drift_m=drift,
        query_sim_s=round(sim_s, 3),
    )
    if isinstance(decision, PlannerUnavailable):
        run.n_errors += len(decision.errors)
        entry.error = "; ".join(decision.errors) or decision.reason
        entry.source = run.planner.name
        return run.stop(entry, f"planner unavailable: {decision.reason}")
    run.n_errors += len(decision.errors)
    ws.apply_planner_flags(decision.flags)
    entry.skill, entry.reasoning = decision.skill, decision.reasoning
    entry.error = "; ".join(decision.errors) or None
    entry.source, entry.planner_flags = decision.source, dict(decision.flags)
    if decision.skill in (DONE_SKILL, ABORT_SKILL):
        run.said_done = decision.skill == DONE_SKILL
        return run.stop(entry, decision.skill + ": " + decision.reasoning)
    return _act(run, entry, decision, t_q)


def _act(run: _Run, entry: TraceEntry, decision: Decision, t_q: float) -> bool:
    """Run the chosen skill, apply a due disturbance, observe again; False when the run ends
    (the simulation diverged: the run says so and is not a success)."""
    skill, task, ws = decision.skill, run.task, run.ws
    ok, dur, note, diverged = _run_skill(task, run.library, skill, ws, run.max_skill_s)
    run.skills_run.append(skill)
    run.skill_times[skill] = run.skill_times.get(skill, 0.0) + dur
    ws.record(skill, succeeded=ok, t_s=t_q, duration_s=dur, note=note)
    entry.skill_ok, entry.skill_note = ok, note
    if diverged:
        entry.skill_ok = False
        return run.stop(entry, note or "simulation diverged")
    index = len(run.skills_run) - 1
    if run.options.after_skill is not None:
        run.options.after_skill(task, skill, index)
    run.disturbance = run.disturbance or _disturb(task, run.options.disturb, skill, index)
    flags, image = task.observe()
    ws.observe(flags, image, task.world.t)
    entry.flags_after = ws.snapshot()
    run.trace.append(entry)
    return True


def _result(run: _Run, wall0: float) -> RunResult:
    """The ground truth judged, the stance's report, and the run's record."""
    task, w = run.task, run.task.world
    out = task.outcome()
    stance = w.monitor.report(float(w.t))
    task_details = {
        k: v for k, v in out.items() if k not in _OUTCOME_FIELDS and v is not None
    } | out["details"]
    return RunResult(
        success=bool(out["success"] and run.said_done),
        instruction=run.instruction,
        task=run.template.name,
        planner=run.planner.name,
        queries=len(run.trace),
        trace=run.trace,
        skills_run=run.skills_run,
        motion_time_s=float(sum(run.skill_times.values())),
        skill_times_s=run.skill_times,
        fell=out["fell"],
        planner_errors=run.n_errors,
        stop_reason=run.stop_reason,
        flag_schema=[f.to_dict() for f in run.schema],
        setup_errors=run.setup_errors,
        max_query_base_drift_m=run.max_drift,
        base_drift_m=stance.base_drift_m,
        all_feet_in_contact=stance.all_feet_in_contact,
        sim_time_s=float(w.t),
        wall_time_s=time.perf_counter() - wall0,
        seed=run.options.seed,
        realism=w.sim.realism.level,
        details={
            **task_details,
            "history": run.ws.history,
            "disturbance": run.disturbance,
            "ground_truth_goal_met": bool(out["success"]),
            "estimator": w.drift.summary(),
        },
        images=run.images,
    )
