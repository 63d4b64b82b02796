"""Walking goals of issue 12 and the paper's locomotion trade-off (Sec. III), measured.

    PYTHONPATH=. python analysis/bench_walk.py [--quick] [--realism nominal] [--out ...]

In one run, with the model-based controller (`calfarm_kin.locomotion.ModelBasedWalker`):
- tracking: vx 0.3 m/s, vy 0.15 m/s, wz 0.5 rad/s, each for 10 s measured after the first
  second; goal mean error <= 15 % of the command;
- robustness: 60 s of random commands changing every 2 s, friction 0.4 and 1.0, with and
  without a 0.5 kg box in the left gripper (slider out); goal no fall;
- pushes: 0.1 s lateral pushes of 20 N (the goal) and more, while walking at 0.3 m/s;
- real-time factor of walking with the controller in the loop (goal >= 5x), next to bare physics;
- trade-off: the same commands on the stock Go2 (example-robot-data) and on ours: velocity error,
  cost of transport, deepest knee flex against the arm's 8 deg knee stop, swing clearance; and
  the swing clearance at which the knee stop would start to bind.

Every run reads the state as `--realism` has it (ideal: the simulator's truth; nominal, harsh:
sensors, latency and the base estimator, docs/robot.md); the estimator's drift against the truth
is reported per random run. Results go to analysis/results/walk (ideal) or walk_<realism>.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from bench_walk_range import bare_physics_rtf, peer_row, run_suite  # noqa: E402

from calfarm_kin.design import param  # noqa: E402
from calfarm_kin.locomotion.interface import CommandLimits  # noqa: E402
from calfarm_kin.locomotion.run import WalkOptions, random_commands, run_walk  # noqa: E402
from calfarm_kin.skills.tasks import walk as walk_task  # noqa: E402
from calfarm_kin.state.realism import REALISM_LEVELS  # noqa: E402

GOAL_RTF = 5.0
TRACK = {"vx": 0.3, "vy": 0.15, "wz": 0.5}
REALISM = {"level": "nominal"}  # the state every run reads (main sets it from --realism)


def _walk(**kw) -> dict:
    return run_walk(options=WalkOptions(realism=REALISM["level"], **kw)).to_dict()


def tracking(robot: str, duration: float) -> dict:
    out = {}
    for comp, val in TRACK.items():
        r = _walk(robot=robot, duration_s=duration + 1.0, **{comp: val})
        err = r["velocity_error"][comp]
        verdict = walk_task.judge(r)
        out[comp] = {
            "command": val,
            "achieved": r["achieved"][comp],
            "mean_abs_error": err,
            "relative_error": err / abs(val),
            "fell": r["fell"],
            "success": verdict.success,
            "failures": verdict.reasons,
            "cost_of_transport": r["cost_of_transport"],
            "min_knee_margin_deg": r["min_knee_margin_deg"],
            "foot_clearance_m": r["foot_clearance_m"],
            "realtime_factor": r["realtime_factor"],
            "cross_errors": r["velocity_error"],
        }
    return out


def random_runs(duration: float, seeds) -> list:
    rows = []
    for friction in (0.4, 1.0):
        for payload in (0.0, 0.5):
            for seed in seeds:
                # carrying walks the slower carry trot, whose command limits are lower
                lim = CommandLimits.carry() if payload else None
                r = _walk(
                    commands=random_commands(seed, duration, limits=lim),
                    duration_s=duration,
                    friction=friction,
                    payload_kg=payload,
                    seed=seed,
                )
                rows.append(
                    {
                        "friction": friction,
                        "payload_kg": payload,
                        "seed": seed,
                        "fell": r["fell"],
                        "fall_time_s": r["fall_time_s"],
                        "payload_held": r["payload_held"],
                        "payload_lost_at_s": r["details"]["payload_lost_at_s"],
                        "payload_max_offset_m": r["details"]["payload_max_offset_m"],
                        "payload_mean_squeeze_n": r["details"]["payload_mean_squeeze_n"],
                        "payload_peak_friction_n": r["details"]["payload_peak_friction_n"],
                        "velocity_error": r["velocity_error"],
                        "min_base_height_m": r["min_base_height_m"],
                        "min_knee_margin_deg": r["min_knee_margin_deg"],
                        "realtime_factor": r["realtime_factor"],
                        "estimator": r["details"]["estimator"],
                    }
                )
    return rows


def pushes(forces) -> list:
    rows = []
    for f in forces:
        for seed in (0, 1):  # the seed picks the push direction (left or right)
            r = _walk(vx=0.3, duration_s=8.0, push_n=f, push_at_s=4.0, seed=seed)
            rows.append(
                {
                    "push_n": f,
                    "seed": seed,
                    "fell": r["fell"],
                    "min_base_height_m": r["min_base_height_m"],
                }
            )
    return rows


def grip_margin(efforts, duration: float, seed: int = 0) -> list:
    """60 s random carry at friction 1.0 with softer squeezes: the grip is friction only."""
    rows = []
    for effort in efforts:
        r = _walk(
            commands=random_commands(seed, duration, limits=CommandLimits.carry()),
            duration_s=duration,
            friction=1.0,
            payload_kg=0.5,
            seed=seed,
            grip_effort_n=effort,
        )
        det = r["details"]
        rows.append(
            {
                "grip_effort_n": effort,
                "seed": seed,
                "fell": r["fell"],
                "payload_held": r["payload_held"],
                "payload_lost_at_s": det["payload_lost_at_s"],
                "payload_max_offset_m": det["payload_max_offset_m"],
                "payload_mean_squeeze_n": det["payload_mean_squeeze_n"],
                "payload_peak_friction_n": det["payload_peak_friction_n"],
            }
        )
    return rows


def clearance_sweep(clearances, duration: float) -> list:
    """Min knee margin of our robot walking 0.3 m/s with higher and higher swing apexes."""
    rows = []
    for h in clearances:
        r = _walk(vx=0.3, duration_s=duration, clearance_m=h)
        rows.append(
            {
                "clearance_cmd_m": h,
                "foot_clearance_m": r["foot_clearance_m"],
                "min_knee_margin_deg": r["min_knee_margin_deg"],
                "fell": r["fell"],
                "cost_of_transport": r["cost_of_transport"],
            }
        )
    return rows


def _grip_md(res: dict) -> list:
    """The carry grip's margin: friction load measured while trotting vs the pads' capacity."""
    carried = [r for r in res["random"] if r["payload_kg"] > 0]
    if not carried:
        return []
    mu = res["grip"]["pad_friction"]
    squeeze = min(r["payload_mean_squeeze_n"] for r in carried)
    peak = max(r["payload_peak_friction_n"] for r in carried)
    lines = [
        "",
        f"Carry grip: two pads squeeze the box with {squeeze:.1f} N in total (mean, least of "
        f"the runs); with pad friction {mu} they can carry {mu * squeeze:.0f} N of friction. The "
        f"largest friction load measured in the {len(carried)} random carries (sampled every "
        f"50 Hz tick) was {peak:.1f} N (box weight {9.81 * 0.5:.1f} N): margin "
        f"{mu * squeeze / peak:.1f}x. Softer squeezes, same 60 s random carry (friction 1.0):",
        "",
        "| squeeze command per pad [N] | measured squeeze per pad [N] | box held | "
        "slid out at [s] | moved while held [mm] | peak friction while held [N] |",
        "|---|---|---|---|---|---|",
    ]
    for row in res["grip"]["margin"]:
        lost = row["payload_lost_at_s"]
        moved = "-" if lost is not None else f"{1e3 * row['payload_max_offset_m']:.1f}"
        lines.append(
            f"| {row['grip_effort_n']:.0f} | {row['payload_mean_squeeze_n'] / 2:.1f} | "
            f"{row['payload_held']} | "
            f"{'-' if lost is None else f'{lost:.1f}'} | {moved} | "
            f"{row['payload_peak_friction_n']:.1f} |"
        )
    return lines


def _estimator_md(res: dict) -> list:
    """The base estimate against the truth over each random run (none on ideal state)."""
    rows = [r for r in res["random"] if r.get("estimator")]
    if not rows:
        return []
    lines = [
        "",
        f"Base estimator against the truth ({res['realism']}), each 60 s random run "
        "(horizontal position; velocity in the world frame, sampled at 50 Hz):",
        "",
        "| friction | payload [kg] | seed | walked [m] | final error [mm] | max error [mm] | "
        "error per metre walked | velocity RMS error [m/s] | yaw error [deg] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        e = r["estimator"]
        per_m = (
            "-" if e["position_error_per_m"] is None else f"{100 * e['position_error_per_m']:.2f} %"
        )
        lines.append(
            f"| {r['friction']} | {r['payload_kg']} | {r['seed']} | {e['walked_m']:.1f} | "
            f"{1e3 * e['position_error_m']:.0f} | {1e3 * e['max_position_error_m']:.0f} | "
            f"{per_m} | {e['velocity_rms_m_s']:.3f} | {np.degrees(e['yaw_error_rad']):.2f} |"
        )
    return lines


PEERS = (
    "| MuJoCo Playground Go1 joystick (50 Hz / 4 ms) | vx 1.5, vy 0.8, wz 1.2 | flat + rough "
    "variants | kicks up to ~3 m/s for 0.05-0.2 s |",
    "| legged_gym / Isaac Lab Go2 rough | +-1 m/s, +-1 rad/s | slopes to 0.4, stairs 5-23 cm | "
    "1 m/s push every 15 s |",
    "| MIT Cheetah 3 convex MPC | 3 m/s forward, 1 m/s lateral, 180 deg/s | blind stairs | - |",
)


def _peers_md(res: dict) -> list:
    """The peers' envelope (issue 27's table) with ours from bench_walk_range's run."""
    suite = res.get("range_suite")
    if not suite:
        return []
    return [
        "",
        f"## Against the peers (issue 27; details in `{suite['file']}`)",
        "",
        "| system | commands (vx / vy / wz) | ground | pushes |",
        "|---|---|---|---|",
        *PEERS,
        suite["peer_row"],
    ]


def _md(res: dict) -> str:
    g = res["goals"]
    lines = [
        "# Walking benchmark (issue 12)",
        "",
        f"Command: `{res['command']}`, {res['date']}. State: {res['realism']}. Model-based trot "
        "(balance QP + Raibert footholds), MuJoCo, sphere feet, 4 ms physics, 50 Hz control. "
        f"Machine: {res['cpus']} CPUs, load average {res['load_average_start']:.1f} at the "
        f"start and {res['load_average_end']:.1f} at the end (timings scale with it).",
        "",
        "## Goals",
        "",
        "| goal | measured | pass |",
        "|---|---|---|",
    ]
    for comp, row in res["tracking"]["calfarm"].items():
        ok = row["success"]
        lines.append(
            f"| {comp} {row['command']} tracked within 15 % over 10 s | "
            f"{100 * row['relative_error']:.1f} % (achieved {row['achieved']:.3f}) | "
            f"{'yes' if ok else 'NO'} |"
        )
    for row in res["random"]:
        held = "" if row["payload_held"] is None else f", box held: {row['payload_held']}"
        if row.get("payload_lost_at_s") is not None:
            held += f" (slid out at {row['payload_lost_at_s']:.1f} s)"
        elif row.get("payload_max_offset_m") is not None:
            held += f" (moved <= {1e3 * row['payload_max_offset_m']:.1f} mm)"
        lines.append(
            f"| 60 s random commands, friction {row['friction']}, payload "
            f"{row['payload_kg']} kg, seed {row['seed']}: no fall | fell: {row['fell']}"
            f"{held} | {'yes' if not row['fell'] else 'NO'} |"
        )
    carried = [r for r in res["random"] if r["payload_kg"] > 0]
    lines.append(
        f"| the 0.5 kg box stays in the gripper | held in "
        f"{sum(bool(r['payload_held']) for r in carried)}/{len(carried)} runs | "
        f"{'yes' if g['payload_held'] else 'NO'} |"
    )
    cs = res["carry_straight"]
    lines.append(
        f"| carry 0.5 kg at vx 0.3 for {cs['duration_s']:.0f} s with a 20 N push | "
        f"fell: {cs['fell']}, box held: {cs['payload_held']} | "
        f"{'yes' if cs['payload_held'] and not cs['fell'] else 'NO'} |"
    )
    p20 = [r for r in res["pushes"] if r["push_n"] == 20]
    lines.append(
        f"| 20 N lateral push survived | falls: {sum(r['fell'] for r in p20)}/{len(p20)} "
        f"| {'yes' if g['push_20n'] else 'NO'} |"
    )
    lines.append(
        f"| real-time factor >= 5x | {g['realtime_factor']:.1f}x (bare physics "
        f"{res['bare_physics_rtf']:.1f}x) | {'yes' if g['rtf'] else 'NO'} |"
    )
    lines += _peers_md(res)
    lines += _grip_md(res)
    lines += _estimator_md(res)
    lines += [
        "",
        "Pushes at 0.3 m/s (0.1 s, lateral):",
        "",
        "| push [N] | falls / runs |",
        "|---|---|",
    ]
    for f in sorted({r["push_n"] for r in res["pushes"]}):
        rr = [r for r in res["pushes"] if r["push_n"] == f]
        lines.append(f"| {f} | {sum(r['fell'] for r in rr)}/{len(rr)} |")
    lines += [
        "",
        "## Locomotion trade-off: stock Go2 vs ours (same controller, same commands)",
        "",
        "| command | robot | velocity error | cost of transport | min knee margin to the "
        "8 deg stop [deg] | swing clearance [m] |",
        "|---|---|---|---|---|---|",
    ]
    for comp in TRACK:
        for rb in ("stock", "calfarm"):
            row = res["tracking"][rb][comp]
            lines.append(
                f"| {comp} {row['command']} | {rb} | {row['mean_abs_error']:.4f} | "
                f"{row['cost_of_transport']:.2f} | {row['min_knee_margin_deg']:.1f} | "
                f"{row['foot_clearance_m']:.3f} |"
            )
    lines += [
        "",
        "Swing apex against the knee stop (ours, 0.3 m/s):",
        "",
        "| commanded apex [m] | measured clearance [m] | min knee margin [deg] | fell |",
        "|---|---|---|---|",
    ]
    for row in res["clearance_sweep"]:
        lines.append(
            f"| {row['clearance_cmd_m']:.2f} | {row['foot_clearance_m']:.3f} | "
            f"{row['min_knee_margin_deg']:.1f} | {row['fell']} |"
        )
    lines += [
        "",
        res["verdict"],
        "",
        "Definitions: velocity error = mean over gait cycles (after the first second) of "
        "|cycle-mean body velocity - command|; cost of transport = sum over leg joints of "
        "|tau * qdot| dt (no regeneration) / (m g distance); knee margin = deepest front "
        "calf angle minus the knee stop (stock fold limit + 8 deg), the same angle for both "
        "robots; clearance = mean swing apex of the foot sphere's lowest point.",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="default analysis/results/walk[_<realism>]")
    ap.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    ap.add_argument("--realism", default="nominal", choices=REALISM_LEVELS)
    ap.add_argument(
        "--no-range", action="store_true", help="leave out bench_walk_range.py's suite (issue 27)"
    )
    args = ap.parse_args(argv)
    REALISM["level"] = args.realism
    name = "walk" if args.realism == "ideal" else f"walk_{args.realism}"
    args.out = args.out or str(Path(__file__).parent / "results" / name)
    dur = 2.0 if args.quick else 10.0
    rdur = 6.0 if args.quick else 60.0
    seeds = (0,) if args.quick else (0, 1)
    t0 = time.perf_counter()
    res = {
        "command": "PYTHONPATH=. python analysis/bench_walk.py"
        + (" --quick" * args.quick)
        + f" --realism {args.realism}",
        "realism": args.realism,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "load_average_start": os.getloadavg()[0],
        "cpus": os.cpu_count(),
    }
    res["tracking"] = {rb: tracking(rb, dur) for rb in ("calfarm", "stock")}
    res["random"] = random_runs(rdur, seeds)
    carry = _walk(vx=0.3, duration_s=dur, payload_kg=0.5, push_n=20.0, push_at_s=dur / 2)
    res["carry_straight"] = {
        "fell": carry["fell"],
        "payload_held": carry["payload_held"],
        "payload_lost_at_s": carry["details"]["payload_lost_at_s"],
        "achieved": carry["achieved"],
        "duration_s": dur,
    }
    res["grip"] = {
        "pad_friction": param("pad_friction_slide"),
        "rated_effort_n": param("gripper_effort_n"),
        "margin": grip_margin((15.0, 10.0, 5.0) if not args.quick else (10.0,), rdur),
    }
    res["pushes"] = pushes((20.0, 40.0, 80.0, 120.0, 160.0) if not args.quick else (20.0,))
    res["bare_physics_rtf"] = bare_physics_rtf()
    res["clearance_sweep"] = clearance_sweep((0.07, 0.10, 0.13) if not args.quick else (0.07,), dur)
    rtfs = [row["realtime_factor"] for row in res["tracking"]["calfarm"].values()]
    rtfs += [row["realtime_factor"] for row in res["random"]]
    tr = res["tracking"]["calfarm"]
    res["goals"] = {
        "tracking": all(r["success"] for r in tr.values()),
        "random_no_fall": not any(r["fell"] for r in res["random"]),
        "payload_held": all(bool(r["payload_held"]) for r in res["random"] if r["payload_kg"] > 0),
        "push_20n": not any(r["fell"] for r in res["pushes"] if r["push_n"] == 20.0),
        "realtime_factor": float(np.median(rtfs)),
        "rtf": float(np.median(rtfs)) >= GOAL_RTF,
    }
    st, ca = res["tracking"]["stock"], res["tracking"]["calfarm"]
    margin_c = min(r["min_knee_margin_deg"] for r in ca.values())
    margin_s = min(r["min_knee_margin_deg"] for r in st.values())
    res["verdict"] = (
        f"Knee stop: walking uses at most the front calf angle that leaves {margin_c:.1f} deg to "
        f"the 8 deg stop on ours ({margin_s:.1f} deg on the stock Go2, measured against the same "
        "angle); swing clearance "
        f"{np.mean([r['foot_clearance_m'] for r in ca.values()]):.3f} m vs "
        f"{np.mean([r['foot_clearance_m'] for r in st.values()]):.3f} m; cost of transport "
        f"{np.mean([r['cost_of_transport'] for r in ca.values()]):.2f} vs "
        f"{np.mean([r['cost_of_transport'] for r in st.values()]):.2f} (ours vs stock, mean of "
        "the three commands). The paper's claim that the stop leaves walking unaffected holds "
        f"if the margin stays > 0: {'CONFIRMED' if margin_c > 0 else 'REFUTED'} for this gait."
    )
    if not args.no_range:  # issue 27's ground, kicks, carry, range, soak and cost
        suite = run_suite(args.realism, args.quick, 1.0 if args.quick else 30.0)
        res["range_suite"] = {
            "file": f"walk_range{'' if args.realism == 'ideal' else '_' + args.realism}.md",
            "peer_row": peer_row(suite),
        }
    res["wall_time_s"] = time.perf_counter() - t0
    res["load_average_end"] = os.getloadavg()[0]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(res, indent=2) + "\n")
    out.with_suffix(".md").write_text(_md(res))
    print(_md(res))
    return 0 if all(v for k, v in res["goals"].items() if isinstance(v, bool)) else 1


if __name__ == "__main__":
    sys.exit(main())
