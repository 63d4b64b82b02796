"""The campaign kinds of `calfarm campaign`: their jobs, how their records are summarised, figures.

depth-noise: the paper's Sec. V-E protocol (fixed placements x noise samples x noise levels) on
the grasp skill. task-success: random placements per task. walk: random velocity commands
over friction x payload x push x seed.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from calfarm_kin import scenario_registry
from calfarm_kin.campaign.jobs import robot_for_jobs, task_rollout_job, walk_job
from calfarm_kin.campaign.runner import CampaignResult, Job, JobRecord, run_campaign
from calfarm_kin.errors import CalfarmError

if TYPE_CHECKING:
    from calfarm_kin.model.robot import Robot

__all__ = [
    "KINDS",
    "PAPER_DEPTH_NOISE",
    "DEPTH_NOISE_LEVELS_M",
    "wilson",
    "depth_noise_jobs",
    "summarise_depth_noise",
    "plot_depth_noise",
    "task_success_jobs",
    "summarise_task_success",
    "drift_stats",
    "plot_task_success",
    "run_study",
]

KINDS = ("depth-noise", "task-success", "walk")
# paper Sec. V-E: 70-74 % up to 10 mm, 54 % at 30 mm
PAPER_DEPTH_NOISE = {
    0.0: (0.70, 0.74),
    0.005: (0.70, 0.74),
    0.010: (0.70, 0.74),
    0.030: (0.54, 0.54),
}
DEPTH_NOISE_LEVELS_M = (0.0, 0.005, 0.010, 0.020, 0.030)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate k/n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, c - h), min(1.0, c + h))


def _positive(name: str, n: object) -> int:
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise CalfarmError(f"{name} must be a positive integer, got {n!r}")
    return n


def _results(recs: Iterable[JobRecord]) -> list[dict[str, Any]]:
    """The results of the jobs that finished (an error record has none)."""
    return [r.result for r in recs if r.ok and r.result is not None]


# --------------------------------------------------------------------------- depth noise


def depth_noise_jobs(
    *,
    levels_m: Iterable[float] = DEPTH_NOISE_LEVELS_M,
    placements: int = 8,
    samples: int = 20,
    robot: Robot | None = None,
    max_time_s: float | None = None,
    near: bool = False,
    realism: str = "nominal",
) -> list[Job]:
    """One grasp rollout per (level, fixed placement, noise sample); seed 100000 level + 1000
    placement + sample, as the serial study always used; the rest of the robot's sensors and
    actuators as `realism` has them (the depth noise is the study's level)."""
    from calfarm_kin.skills.scene import fixed_placements

    _positive("placements", placements)
    _positive("samples", samples)
    levels = [float(s) for s in levels_m]
    if not levels or any(not (math.isfinite(s) and s >= 0) for s in levels):
        raise CalfarmError(f"noise levels must be finite and >= 0 m, got {list(levels_m)}")
    robot = robot if robot is not None else robot_for_jobs()
    places = [p.as_dict() for p in fixed_placements(robot, "grasp", placements, near=near)]
    jobs = []
    for li, sigma in enumerate(levels):
        for pi, place in enumerate(places):
            for s in range(samples):
                params: dict[str, Any] = {
                    "task": "grasp",
                    "seed": 100_000 * li + 1_000 * pi + s,
                    "depth_noise_m": sigma,
                    "placement": place,
                    "realism": realism,
                }
                if max_time_s is not None:
                    params["max_time_s"] = float(max_time_s)
                if near:  # the placements are the within-reach ones (no walking)
                    params["near"] = True
                jobs.append(
                    Job(f"sigma{sigma * 1e3:g}mm-place{pi}-sample{s}", task_rollout_job, params)
                )
    return jobs


def summarise_depth_noise(res: CampaignResult) -> dict[str, Any]:
    """Success rate, Wilson CI, perception error and failure phases per noise level."""
    by_level: dict[float, list[JobRecord]] = {}
    for rec in res.records:
        by_level.setdefault(rec.params["depth_noise_m"], []).append(rec)
    rows = []
    for sigma in sorted(by_level):
        recs = by_level[sigma]
        outs = _results(recs)
        ok = sum(bool(o["success"]) for o in outs)
        n = len(outs)
        errs = [o["perception_error_m"]["median"] for o in outs if o["perception_error_m"].get("n")]
        reasons: Counter[str] = Counter()
        for o in outs:
            for f in o["failures"]:  # "Phase: reason after N s" -> "Phase: reason"
                reasons[f.split(" after ")[0]] += 1
            if not o["success"] and not o["failures"]:
                reasons["Done but object not lifted"] += 1
        lo, hi = wilson(ok, n)
        rows.append(
            {
                "sigma_m": sigma,
                "trials": n,
                "successes": ok,
                "rate": ok / n if n else None,
                "ci95": [lo, hi],
                "paper": PAPER_DEPTH_NOISE.get(round(sigma, 3)),
                "median_pg_error_m": float(np.median(errs)) if errs else None,
                "mean_sim_time_s": float(np.mean([o["sim_time_s"] for o in outs]))
                if outs
                else None,
                "failure_phases": dict(reasons),
                "failed_runs": n - ok,
                "mean_walked_m": float(np.mean([o.get("walked_m", 0.0) for o in outs]))
                if outs
                else None,
                "job_errors": sum(not r.ok for r in recs),
                "estimator": drift_stats(o.get("estimator") for o in outs),
            }
        )
    places = []
    for rec in res.records:
        if rec.params["placement"] not in places:
            places.append(rec.params["placement"])
    return {
        "protocol": {
            "placements": places,
            "task": "grasp",
            "samples": len(res.records) // max(1, len(rows) * len(places)),
            "levels_m": sorted(by_level),
            "near": any(bool(r.params.get("near")) for r in res.records),
        },
        "levels": rows,
        "wall_time_s": res.wall_time_s,
        "workers": res.workers,
    }


def plot_depth_noise(summary: dict[str, Any], path: str | Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lv = [r for r in summary["levels"] if r["rate"] is not None]
    x = [r["sigma_m"] * 1e3 for r in lv]
    y = [r["rate"] * 100 for r in lv]
    lo = [max(0.0, r["rate"] * 100 - r["ci95"][0] * 100) for r in lv]
    hi = [max(0.0, r["ci95"][1] * 100 - r["rate"] * 100) for r in lv]
    fig, ax = plt.subplots(figsize=(5, 3.4))
    trials = lv[0]["trials"] if lv else 0
    ax.errorbar(
        x,
        y,
        yerr=[lo, hi],
        fmt="o-",
        capsize=3,
        label=f"ours (MuJoCo, {trials} trials/level, 95 % CI)",
    )
    px = [s * 1e3 for s in PAPER_DEPTH_NOISE]
    ax.vlines(
        px,
        [v[0] * 100 - 1 for v in PAPER_DEPTH_NOISE.values()],
        [v[1] * 100 + 1 for v in PAPER_DEPTH_NOISE.values()],
        colors="C3",
        lw=6,
        alpha=0.6,
        label="paper (Sec. V-E)",
    )
    ax.set_xlabel("depth noise std [mm]")
    ax.set_ylabel("grasp success [%]")
    ax.set_ylim(0, 105)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


# --------------------------------------------------------------------------- task success


_TASKS = scenario_registry.names("task")  # the scenarios task-success runs by default


def task_success_jobs(
    *,
    tasks: Iterable[str] = _TASKS,
    trials: int = 20,
    seed0: int = 0,
    near: bool = False,
    realism: str = "nominal",
) -> list[Job]:
    """`trials` rollouts per task (the registry's tasks by default) with placements (and noise)
    seeded seed0 .. seed0 + trials - 1, as `tasks.run_random_trials` draws them."""
    _positive("trials", trials)
    for t in tasks:
        if t not in _TASKS:
            raise CalfarmError(f"task must be one of {list(_TASKS)}, got {t!r}")
    return [
        Job(
            f"{t}-seed{seed0 + i}",
            task_rollout_job,
            {"task": t, "seed": seed0 + i, "near": bool(near), "realism": realism},
        )
        for t in tasks
        for i in range(trials)
    ]


def drift_stats(summaries: Iterable[dict[str, Any] | None]) -> dict[str, Any] | None:
    """The estimator's drift over runs (`sim.EstimatorDrift.summary()` each; None on ideal
    state): walked, largest and median position error, error per metre, velocity RMS."""
    runs = [s for s in summaries if s]
    if not runs:
        return None
    per_m = [s["position_error_per_m"] for s in runs if s["position_error_per_m"] is not None]
    return {
        "runs": len(runs),
        "mean_walked_m": float(np.mean([s["walked_m"] for s in runs])),
        "median_position_error_m": float(np.median([s["position_error_m"] for s in runs])),
        "max_position_error_m": float(max(s["max_position_error_m"] for s in runs)),
        "median_error_per_m": float(np.median(per_m)) if per_m else None,
        "max_error_per_m": float(max(per_m)) if per_m else None,
        "median_velocity_rms_m_s": float(np.median([s["velocity_rms_m_s"] for s in runs])),
    }


def summarise_task_success(res: CampaignResult) -> list[dict[str, Any]]:
    """One row per task: rate with Wilson CI, recoveries, stance and perception numbers."""
    rows = []
    tasks = list(dict.fromkeys(r.params["task"] for r in res.records))
    for task in tasks:
        recs = [r for r in res.records if r.params["task"] == task]
        outs = _results(recs)
        n, ok = len(outs), sum(bool(o["success"]) for o in outs)
        lo, hi = wilson(ok, n)
        errs = [o["perception_error_m"]["median"] for o in outs if o["perception_error_m"].get("n")]
        rows.append(
            {
                "task": task,
                "trials": n,
                "successes": ok,
                "rate": ok / n if n else None,
                "ci95": [lo, hi],
                "recoveries": int(sum(o["recoveries"] for o in outs)),
                "failure_phases": dict(
                    Counter(f.split(":")[0] for o in outs for f in o["failures"])
                ),
                "all_feet_in_contact": all(o["all_feet_in_contact"] for o in outs),
                "max_base_drift_m": max((o["base_drift_m"] for o in outs), default=None),
                "max_foot_slip_m": max((o["max_foot_slip_m"] for o in outs), default=None),
                "median_pg_error_m": float(np.median(errs)) if errs else None,
                "mean_sim_time_s": float(np.mean([o["sim_time_s"] for o in outs]))
                if outs
                else None,
                "job_errors": sum(not r.ok for r in recs),
                "placements": "near" if any(r.params.get("near") for r in recs) else "far",
                # every timeout or loss by seed (recovered or not), and the runs that failed
                "failures": {
                    f"seed {o['seed']}": list(o["failures"]) for o in outs if o["failures"]
                },
                "failed_trials": {
                    f"seed {o['seed']}": o.get("failed_phase") for o in outs if not o["success"]
                },
                "feet_planted_while_manipulating": all(
                    o.get("feet_planted_while_manipulating", True) for o in outs
                ),
                "start_distance_m": [
                    min((o["start_distance_m"] for o in outs), default=None),
                    max((o["start_distance_m"] for o in outs), default=None),
                ],
                "mean_walked_m": float(np.mean([o.get("walked_m", 0.0) for o in outs]))
                if outs
                else None,
                "realism": outs[0].get("realism", "ideal") if outs else None,
                "estimator": drift_stats(o.get("estimator") for o in outs),
            }
        )
    return rows


def plot_task_success(rows: list[dict[str, Any]], path: str | Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in rows if r["rate"] is not None]
    fig, ax = plt.subplots(figsize=(5, 3.4))
    x = np.arange(len(rows))
    y = [r["rate"] * 100 for r in rows]
    err = [
        [r["rate"] * 100 - r["ci95"][0] * 100 for r in rows],
        [r["ci95"][1] * 100 - r["rate"] * 100 for r in rows],
    ]
    ax.bar(x, y, yerr=err, capsize=4, color="C0")
    ax.set_xticks(x, [f"{r['task']}\n({r['successes']}/{r['trials']})" for r in rows])
    ax.set_ylabel("success [%] (95 % CI)")
    ax.set_ylim(0, 105)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


# --------------------------------------------------------------------------- one entry point


def walk_jobs(
    *,
    frictions: Iterable[float] = (0.4, 1.0),
    payloads_kg: Iterable[float] = (0.0, 0.5),
    pushes_n: Iterable[float] = (0.0, 20.0),
    seeds: int = 2,
    duration_s: float = 20.0,
    realism: str = "nominal",
) -> list[Job]:
    """Walking runs on random commands over friction x payload x push x seed."""
    _positive("seeds", seeds)
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise CalfarmError(f"duration_s must be a positive number of seconds, got {duration_s!r}")
    return [
        Job(
            f"walk-mu{mu:g}-m{m:g}-push{f:g}-seed{k}",
            walk_job,
            {
                "seed": k,
                "friction": mu,
                "payload_kg": m,
                "push_n": f,
                "duration_s": float(duration_s),
                "realism": realism,
            },
        )
        for mu in frictions
        for m in payloads_kg
        for f in pushes_n
        for k in range(seeds)
    ]


def summarise_walk(res: CampaignResult) -> list[dict[str, Any]]:
    """One row per (friction, payload, push): runs, falls, payload held, velocity error."""
    groups: dict[tuple[float, float, float], list[JobRecord]] = {}
    for r in res.records:
        key = (r.params["friction"], r.params["payload_kg"], r.params["push_n"])
        groups.setdefault(key, []).append(r)
    rows = []
    for (mu, m, f), recs in groups.items():
        outs = _results(recs)
        errs = [
            float(np.mean(v))
            for o in outs
            if (v := [e for e in (o.get("velocity_error") or {}).values() if e is not None])
        ]
        rows.append(
            {
                "friction": mu,
                "payload_kg": m,
                "push_n": f,
                "runs": len(outs),
                "falls": sum(bool(o["fell"]) for o in outs),
                "payload_held": (sum(bool(o.get("payload_held")) for o in outs) if m > 0 else None),
                "mean_velocity_error": float(np.mean(errs)) if errs else None,
                "job_errors": sum(not r.ok for r in recs),
            }
        )
    return rows


def plot_walk(rows: list[dict[str, Any]], path: str | Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.4))
    labels = [f"mu {r['friction']:g}\n{r['payload_kg']:g} kg\n{r['push_n']:g} N" for r in rows]
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r["runs"] - r["falls"] for r in rows], 0.4, label="no fall")
    ax.bar(x + 0.2, [r["payload_held"] or 0 for r in rows], 0.4, label="payload held")
    ax.set_xticks(x, labels, fontsize=7)
    ax.set_ylabel("runs")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def run_study(
    kind: str,
    *,
    out_dir: str | Path,
    workers: int = 1,
    address: str | None = None,
    resume: bool = False,
    progress: bool = True,
    **options: Any,
) -> dict[str, Any]:
    """Run campaign `kind` into out_dir (results.jsonl, summary.json, study JSON, figure) and
    return the summary. options: depth-noise (levels_m, placements, samples, max_time_s),
    task-success (tasks, trials, seed0), walk (seeds, duration_s), and every kind's realism."""
    if kind not in KINDS:
        raise CalfarmError(f"campaign kind must be one of {list(KINDS)}, got {kind!r}")
    out = Path(out_dir)
    makers: dict[str, Callable[..., list[Job]]] = {
        "depth-noise": depth_noise_jobs,
        "task-success": task_success_jobs,
        "walk": walk_jobs,
    }
    jobs = makers[kind](**options)
    out.mkdir(parents=True, exist_ok=True)
    res = run_campaign(
        jobs,
        workers=workers,
        address=address,
        results_path=out / "results.jsonl",
        resume=resume,
        progress=progress,
        desc=kind,
    )
    summary = dict(res.to_dict(), kind=kind)
    study: dict[str, Any] | list[dict[str, Any]]
    if kind == "depth-noise":
        study = noise = summarise_depth_noise(res)
        (out / "depth_noise.json").write_text(json.dumps(study, indent=2) + "\n")
        plot_depth_noise(noise, out / "depth_noise.png")
    elif kind == "walk":
        study = walks = summarise_walk(res)
        (out / "walk.json").write_text(json.dumps(study, indent=2) + "\n")
        plot_walk(walks, out / "walk.png")
    else:
        study = tasks = summarise_task_success(res)
        (out / "task_success.json").write_text(json.dumps(study, indent=2) + "\n")
        plot_task_success(tasks, out / "task_success.png")
    summary["study"] = study
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary
