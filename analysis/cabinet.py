"""The paper's long-horizon cabinet task (issue 14, item 3) measured with the rule planner.

    PYTHONPATH=. python analysis/cabinet.py [--seeds 20] [--door-seeds 10] [--drop-seeds 0]
        [--jobs 2] [--realism nominal]

Each run is `calfarm run "place the basket in the cabinet" --planner rule --seed N`: a random
layout from the seed (basket within the left arm's reach, cabinet 1.5-3 m away), flags from the
head camera and the joints, skills chosen by the CABINET template's rules. Success is ground
truth (basket resting inside the cabinet, released, door >= 60 deg) and the planner said done.
Goals: success >= 80 % over the layouts; the door disturbance (the door swung shut right after
the first open_door that opened it) recovered in >= 80 %; the basket dropped after the first
grasp that lifted it (`--drop-seeds`, no goal) re-grasped; motion time beside the paper's 18.6 s
(7.1 s grasp, 9.1 s walk and open the door, 2.4 s place). Writes analysis/results/cabinet.json
and .md, and the trace figure of the first successful nominal run (cabinet_trace.png); on
`--realism nominal` or `harsh` (the skills on the base estimator, docs/robot.md) cabinet_<realism>.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from calfarm_kin.campaign.studies import drift_stats  # noqa: E402
from calfarm_kin.state.realism import REALISM_LEVELS  # noqa: E402

GOAL = 0.8
INSTRUCTION = "place the basket in the cabinet"
PAPER = {"grasp_basket": 7.1, "open_door": 9.1, "place_basket": 2.4, "total": 18.6}
RESULTS = Path(__file__).resolve().parent / "results"


def _one(job) -> dict:
    seed, disturb, figure, realism = job
    from calfarm_kin.model.robot import load_robot
    from calfarm_kin.planner.executive import run_instruction
    from calfarm_kin.planner.trace_figure import draw_trace
    from calfarm_kin.skills.config import TaskConfig

    res = run_instruction(
        load_robot(visual=False),
        INSTRUCTION,
        planner="rule",
        seed=seed,
        disturb=disturb,
        realtime_queries=False,
        config=TaskConfig(realism=realism),
    )
    out = res.to_dict()
    out["disturb"] = disturb
    if figure and res.success:
        draw_trace(res, figure)
        out["trace_figure"] = str(figure)
    return out


def _failures(runs: list[dict]) -> Counter:
    """Every skill that failed ("skill: note") and every unsuccessful run's stop reason."""
    c: Counter = Counter()
    for r in runs:
        for step in r["trace"]:
            if step.get("skill_ok") is False:
                c[f"{step['skill']}: {step.get('skill_note')}"] += 1
        if not r["success"]:
            c[f"run stopped: {r['stop_reason'].split(' (')[0]}"] += 1
    return c


def _summary(nominal: list[dict], door: list[dict], drop: list[dict] = ()) -> dict:
    ok = [r for r in nominal if r["success"]]
    applied = [r for r in door if r["details"].get("disturbance")]
    recovered = [r for r in applied if r["success"]]
    dropped = [r for r in drop if r["details"].get("disturbance")]
    mean = {}
    for k in ("grasp_basket", "open_door", "place_basket"):
        vals = [r["skill_times_s"].get(k, 0.0) for r in ok]
        mean[k] = sum(vals) / len(vals) if vals else None
    totals = [r["motion_time_s"] for r in ok]
    return {
        "layouts": len(nominal),
        "successes": len(ok),
        "success_rate": len(ok) / max(len(nominal), 1),
        "door_runs": len(door),
        "door_disturbance_applied": len(applied),
        "door_recovered": len(recovered),
        "door_recovered_rate": len(recovered) / max(len(door), 1),
        "drop_runs": len(drop),
        "drop_disturbance_applied": len(dropped),
        "drop_recovered": sum(r["success"] for r in dropped),
        "falls": sum(r["fell"] for r in [*nominal, *door, *drop]),
        "mean_skill_times_s": mean,
        "mean_motion_time_s": sum(totals) / len(totals) if totals else None,
        "mean_queries": (sum(r["queries"] for r in ok) / len(ok)) if ok else None,
        "estimator": drift_stats(r["details"].get("estimator") for r in [*nominal, *door, *drop]),
    }


def _f(x) -> str:
    return "-" if x is None else f"{x:.1f}"


def _md(res: dict) -> str:
    s = res["summary"]
    out = [
        "# Cabinet task (issue 14, item 3)",
        "",
        f"`{res['command']}`, {res['date']}, runs finished {res['finished_runs']}, "
        f"{res['wall_s']:.0f} s wall on {res['jobs']} "
        f"processes (load average {res['load'][0]:.1f} at the start). Rule planner, MuJoCo at "
        "2 ms, 50 Hz control, model-based walker (carry trot while the basket is held).",
        "",
        "| goal | measured | pass |",
        "|---|---|---|",
        f"| success >= 80 % over {s['layouts']} random layouts | {s['successes']}/{s['layouts']}"
        f" = {100 * s['success_rate']:.0f} % | {'yes' if s['success_rate'] >= GOAL else 'NO'} |",
        f"| door shut again after it was opened: recovered >= 80 % ({s['door_runs']} runs; "
        f"the door was opened, so the disturbance applied, in {s['door_disturbance_applied']}) "
        f"| {s['door_recovered']}/{s['door_runs']} = {100 * s['door_recovered_rate']:.0f} % | "
        f"{'-' if not s['door_runs'] else 'yes' if s['door_recovered_rate'] >= GOAL else 'NO'} |",
        f"| basket dropped after the first grasp that lifted it: re-grasped and placed (no "
        f"goal; {s['drop_runs']} runs, applied in {s['drop_disturbance_applied']}) | "
        f"{s['drop_recovered']}/{s['drop_runs']} | - |",
        f"| no fall | {s['falls']} falls in {s['layouts'] + s['door_runs'] + s['drop_runs']} "
        f"runs | {'yes' if s['falls'] == 0 else 'NO'} |",
        "",
        "Motion time of the successful nominal runs (mean) beside the paper's one run:",
        "",
        "| skill | measured [s] | paper [s] |",
        "|---|---|---|",
    ]
    for k in ("grasp_basket", "open_door", "place_basket"):
        out.append(f"| {k} | {_f(s['mean_skill_times_s'][k])} | {PAPER[k]} |")
    out.append(f"| total | {_f(s['mean_motion_time_s'])} | {PAPER['total']} |")
    e = s.get("estimator")
    if e:
        per_m = e["median_error_per_m"]
        out += [
            "",
            f"Base estimator against the truth over the {e['runs']} runs: {e['mean_walked_m']:.1f}"
            f" m walked on average, final horizontal error {1e3 * e['median_position_error_m']:.0f}"
            f" mm (median), at most {1e3 * e['max_position_error_m']:.0f} mm, "
            f"{'-' if per_m is None else f'{100 * per_m:.1f} %'} per metre walked (median), "
            f"velocity RMS error {e['median_velocity_rms_m_s']:.3f} m/s (median).",
        ]
    out += ["", "Failures (every failed skill, every unsuccessful run's stop reason):", ""]
    out += ["| skill: reason | count |", "|---|---|"]
    out += [f"| {k} | {v} |" for k, v in res["failures"]] or ["| none | 0 |"]
    out += [
        "",
        "| seed | disturb | success | door [deg] | basket inside | fell | skills run "
        "| motion [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in res["runs"]:
        out.append(
            f"| {r['seed']} | {r['disturb'] or '-'} | {r['success']} | "
            f"{r['details']['door_angle_deg']:.0f} | {r['details']['basket_in_cabinet']} | "
            f"{r['fell']} | "
            f"{', '.join(r['skills_run'])} | {r['motion_time_s']:.1f} |"
        )
    return "\n".join(out) + "\n"


def _write(args, argv, out, figure, runs: list[dict], load, t0: float, n_jobs: int) -> dict:
    """Results over the runs finished so far (written after each one)."""
    drawn = [r["trace_figure"] for r in runs if r.get("trace_figure")]
    if drawn and Path(drawn[0]).exists():
        figure.write_bytes(Path(drawn[0]).read_bytes())  # the first successful layout's trace
    nominal = [r for r in runs if r["disturb"] is None]
    door = [r for r in runs if r["disturb"] == "door"]
    drop = [r for r in runs if r["disturb"] == "drop"]
    res = {
        "command": "PYTHONPATH=. python analysis/cabinet.py " + " ".join(argv or sys.argv[1:]),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "wall_s": time.perf_counter() - t0,
        "jobs": args.jobs,
        "realism": args.realism,
        "load": list(load),
        "paper_s": PAPER,
        "summary": _summary(nominal, door, drop),
        "failures": _failures(runs).most_common(),
        "trace_figure": str(figure.name) if drawn else None,
        "finished_runs": f"{len(runs)}/{n_jobs}",
        "runs": runs,
    }
    out.with_suffix(".json").write_text(json.dumps(res, indent=1) + "\n")
    out.with_suffix(".md").write_text(_md(res))
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--door-seeds", type=int, default=10)
    ap.add_argument("--drop-seeds", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=None, help="default analysis/results/cabinet[_<realism>]")
    ap.add_argument("--realism", default="nominal", choices=REALISM_LEVELS)
    args = ap.parse_args(argv)
    name = "cabinet" if args.realism == "ideal" else f"cabinet_{args.realism}"
    out = Path(args.out or RESULTS / name)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure = out.parent / f"{out.name}_trace.png"
    tmp = Path(os.environ.get("TMPDIR", "/tmp"))
    rl = args.realism
    nominal = [
        (s, None, tmp / f"cabinet_trace_{os.getpid()}_{s}.png", rl) for s in range(args.seeds)
    ]
    door = [(s, "door", None, rl) for s in range(args.door_seeds)]
    drop = [(s, "drop", None, rl) for s in range(args.drop_seeds)]
    h, hd = len(nominal) // 2, len(door) // 2  # interleaved: both goals measured as it goes
    jobs = nominal[:h] + door[:hd] + nominal[h:] + door[hd:] + drop
    load = os.getloadavg()
    t0 = time.perf_counter()
    done: dict[int, dict] = {}
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = {pool.submit(_one, j): k for k, j in enumerate(jobs)}
        for f in as_completed(futures):
            r = f.result()
            done[futures[f]] = r
            print(
                f"seed {r['seed']} {r['disturb'] or '-'}: success {r['success']}, door "
                f"{r['details']['door_angle_deg']:.0f} deg, skills {r['skills_run']}, "
                f"{r['stop_reason']}",
                file=sys.stderr,
                flush=True,
            )
            runs = [done[k] for k in sorted(done)]
            res = _write(args, argv, out, figure, runs, load, t0, len(jobs))
    print(_md(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
