"""Walking range, ground, kicks, soak and cost (issue 27), measured with the model-based walker.

    PYTHONPATH=. python analysis/bench_walk_range.py [--quick] [--realism ideal] [--out ...]

In one run:
- ground: up and down a 15 deg slope, up and down a 6 cm step, 10 m of +-2 cm rough ground, and
  10 cm stairs up (stretch, blind), each at vx 0.5 m/s, 10 seeds; falls, knee-stop margin and
  swing clearance (measured above the ground under the foot) per scene;
- kicks: a 1.5 m/s lateral and a 1.0 m/s fore-aft velocity kick during a 0.5 m/s trot, 10 seeds
  each: seed k kicks at 4 + 0.05 k s (ten phases of the 0.5 s cycle), the sign alternating;
- stop and start: a zero command after 3 s at 0.4 m/s, then a command again: how long after
  the zero command all four feet are planted, and after the new command the first lift-off;
- carrying: the 0.5 kg box in the left gripper across every scene at the carry trot's 0.3 m/s;
- range: a fixed schedule of commands across the controller's limits (published below), with
  the RMS velocity error over its steady gait cycles against the RMS command, and the top speed;
- soak: 30 simulated minutes of random commands (a new one every 2 s over the whole range), a
  random kick of up to (0.8, 0.8) m/s every 10 s, on a field of 3 m flat and +-2 cm rough tiles;
  falls, and the process's memory at the first minute and at the end;
- cost: the controller's wall time per 50 Hz tick (p50, p99) and walking's real-time factor
  against bare physics measured in the same run; cost of transport against speed (ours and the
  stock Go2 under the same controller) drawn as a figure.
Results go to analysis/results/walk_range[_<realism>].{json,md,png}.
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

import numpy as np  # noqa: E402

from calfarm_kin.locomotion.interface import CommandLimits  # noqa: E402
from calfarm_kin.locomotion.run import WalkOptions, random_commands, run_walk  # noqa: E402
from calfarm_kin.locomotion.walk_world import (  # noqa: E402
    WorldOptions,
    load_walking_robot,
    walking_simulator,
)
from calfarm_kin.sim.terrain import parse_terrain  # noqa: E402
from calfarm_kin.state.realism import REALISM_LEVELS  # noqa: E402

SCENES = ("slope:15", "slope:-15", "step:0.06", "step:-0.06", "rough:0.02", "stairs:0.1")
KICKS = {"lateral 1.5 m/s": (0.0, 1.5), "fore-aft 1.0 m/s": (1.0, 0.0)}
SOAK_KICK_M_S = (0.8, 0.8)
REALISM = {"level": "ideal"}


def _walk(**kw) -> dict:
    return run_walk(options=WalkOptions(realism=REALISM["level"], **kw)).to_dict()


def _crossing_s(scene: str, speed: float) -> float:
    """Long enough to walk past the scene's feature (and 10 m of rough ground) and on."""
    return (parse_terrain(scene).feature_end_x_m + 0.8) / speed + 2.0


def ground(seeds) -> list:
    rows = []
    for scene in SCENES:
        for seed in seeds:
            r = _walk(vx=0.5, duration_s=_crossing_s(scene, 0.5), terrain=scene, seed=seed)
            rows.append(
                {
                    "terrain": scene,
                    "seed": seed,
                    "fell": r["fell"],
                    "fall_time_s": r["fall_time_s"],
                    "distance_m": r["details"]["distance_m"],
                    "min_knee_margin_deg": r["min_knee_margin_deg"],
                    "foot_clearance_m": r["foot_clearance_m"],
                    "min_base_height_m": r["min_base_height_m"],
                    "realtime_factor": r["realtime_factor"],
                }
            )
            print(f"ground {scene} seed {seed}: fell {r['fell']}", flush=True)
    return rows


def kicks(seeds) -> list:
    rows = []
    for name, (fwd, lat) in KICKS.items():
        for seed in seeds:
            sign = 1.0 if seed % 2 == 0 else -1.0
            r = _walk(
                vx=0.5,
                duration_s=8.0,
                kick_m_s=(sign * fwd, sign * lat),
                kick_at_s=4.0 + 0.05 * seed,
                seed=seed,
            )
            rows.append(
                {
                    "kick": name,
                    "seed": seed,
                    "sign": sign,
                    "fell": r["fell"],
                    "fall_time_s": r["fall_time_s"],
                }
            )
    return rows


def carrying() -> list:
    rows = []
    for scene in ("flat", *SCENES):
        dur = 10.0 if scene == "flat" else _crossing_s(scene, 0.3)
        r = _walk(vx=0.3, duration_s=dur, terrain=scene, payload_kg=0.5)
        rows.append(
            {
                "terrain": scene,
                "fell": r["fell"],
                "payload_held": r["payload_held"],
                "payload_lost_at_s": r["details"]["payload_lost_at_s"],
                "duration_s": r["duration_s"],
            }
        )
        print(f"carry {scene}: fell {r['fell']} held {r['payload_held']}", flush=True)
    return rows


def range_schedule(limits: CommandLimits, hold_s: float) -> tuple:
    """Each axis to +-its limit and back, then two combined commands, `hold_s` per step."""
    vx, vy, wz = limits.as_array()
    steps = [
        (0.5 * vx, 0, 0),
        (vx, 0, 0),
        (0, 0, 0),
        (-vx, 0, 0),
        (0, 0, 0),
        (0, vy, 0),
        (0, -vy, 0),
        (0, 0, wz),
        (0, 0, -wz),
        (0.5 * vx, 0.5 * vy, 0.5 * wz),
        (-0.5 * vx, -0.5 * vy, -0.5 * wz),
        (0, 0, 0),
    ]
    return tuple(
        {"t_s": k * hold_s, "vx": float(a), "vy": float(b), "wz": float(c)}
        for k, (a, b, c) in enumerate(steps)
    )


def range_run(hold_s: float) -> dict:
    sched = range_schedule(CommandLimits(), hold_s)
    r = _walk(commands=sched, duration_s=hold_s * len(sched))
    rel = {
        k: (r["rms_velocity_error"][k] / r["rms_command"][k]) if r["rms_command"][k] else None
        for k in ("vx", "vy", "wz")
    }
    return {
        "schedule": list(sched),
        "fell": r["fell"],
        "rms_velocity_error": r["rms_velocity_error"],
        "rms_command": r["rms_command"],
        "relative_rms": rel,
        "top_speed_m_s": r["top_speed_m_s"],
        "steady_cycles": r["details"].get("steady_cycles"),
    }


def soak(minutes: float) -> dict:
    dur = 60.0 * minutes
    t0 = time.perf_counter()
    r = _walk(
        commands=random_commands(7, dur),
        duration_s=dur,
        terrain="patches:0.02",
        kick_m_s=SOAK_KICK_M_S,
        kick_every_s=10.0,
        kick_at_s=10.0,
        seed=7,
    )
    return {
        "simulated_s": r["duration_s"],
        "fell": r["fell"],
        "fall_time_s": r["fall_time_s"],
        "memory": r["details"].get("memory"),
        "kicks": r["details"].get("kicks"),
        "distance_m": r["details"]["distance_m"],
        "wall_s": time.perf_counter() - t0,
        "realtime_factor": r["realtime_factor"],
    }


def stop_start() -> dict:
    """Planted after a zero command, lifted after a new one: the times, and the feet's drift."""
    from calfarm_kin.locomotion import run as walk_run

    sched = (
        {"t_s": 0.0, "vx": 0.4, "vy": 0.0, "wz": 0.0},
        {"t_s": 3.0, "vx": 0.0, "vy": 0.0, "wz": 0.0},
        {"t_s": 5.0, "vx": 0.0, "vy": 0.2, "wz": 0.3},
    )
    opt = WalkOptions(commands=sched, duration_s=6.0, realism=REALISM["level"])
    rng = np.random.default_rng(0)
    robot, sim, q_hold = walk_run._start(opt, rng)
    ctrl = walk_run._controller(robot, opt)
    ctrl.reset(sim, q_hold=q_hold)
    walk = walk_run._Walk(opt, walk_run._checked_schedule(opt), robot, sim, ctrl, rng)
    planted = lifted = None
    feet = None
    drift = speed = float("nan")
    for _ in range(300):
        walk.tick()
        t = sim.time_s - walk.t0
        if planted is None and ctrl.standing:
            planted = t
        if planted is not None and feet is None and t >= planted + 0.5:
            feet = sim.foot_positions()
        if feet is not None and t < 5.0:
            drift = float(np.max(np.linalg.norm(sim.foot_positions() - feet, axis=1)))
            speed = float(np.linalg.norm(sim.v()[:2]))
        if t >= 5.0 and lifted is None and not ctrl.standing:
            lifted = t
    return {
        "stop_s": float("nan") if planted is None else planted - 3.0,
        "start_s": float("nan") if lifted is None else lifted - 5.0,
        "gait_cycle_s": ctrl.gait.period_s,
        "feet_drift_planted_m": drift,
        "base_speed_planted_m_s": speed,
    }


def bare_physics_rtf(seconds: float = 5.0) -> float:
    """Real-time factor of `Simulator.step(n)` alone on the walking world, the robot standing."""
    robot = load_walking_robot("calfarm")
    sim = walking_simulator(robot, options=WorldOptions())
    sim.place(robot.standing_configuration())
    n = int(seconds / sim.model.opt.timestep)
    t0 = time.perf_counter()
    sim.step(n)
    return seconds / (time.perf_counter() - t0)


def cost(duration: float) -> dict:
    bare = bare_physics_rtf()
    r = _walk(commands=random_commands(3, duration), duration_s=duration, seed=3)
    bare_after = bare_physics_rtf()
    return {
        "controller_ms_p50": r["controller_ms_p50"],
        "controller_ms_p99": r["controller_ms_p99"],
        "walk_rtf": r["realtime_factor"],
        "bare_physics_rtf": 0.5 * (bare + bare_after),
    }


def cot_curve(speeds, duration: float) -> list:
    rows = []
    for robot in ("stock", "calfarm"):
        for v in speeds:
            r = _walk(robot=robot, vx=v, duration_s=duration)
            rows.append(
                {
                    "robot": robot,
                    "vx": v,
                    "cost_of_transport": r["cost_of_transport"],
                    "achieved": r["achieved"]["vx"],
                    "fell": r["fell"],
                }
            )
    return rows


def _figure(rows: list, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.4))
    for robot, style in (("stock", "o--"), ("calfarm", "s-")):
        rr = [r for r in rows if r["robot"] == robot and not r["fell"]]
        ax.plot(
            [r["achieved"] for r in rr],
            [r["cost_of_transport"] for r in rr],
            style,
            label="stock Go2" if robot == "stock" else "ours (calf arms)",
        )
    ax.set_xlabel("forward speed [m/s]")
    ax.set_ylabel("cost of transport")
    ax.set_title("Same controller, same commands")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _falls(rows: list, key: str, value: str) -> tuple[int, int]:
    rr = [r for r in rows if r[key] == value]
    return sum(r["fell"] for r in rr), len(rr)


def _md(res: dict) -> str:
    c = res["cost"]
    lines = [
        "# Walking range, ground, kicks, soak and cost (issue 27)",
        "",
        f"Command: `{res['command']}`, {res['date']}. State: {res['realism']}. Model-based trot "
        "sensing the ground blind (foot sensors only, no map). Machine: "
        f"{res['cpus']} CPUs, load average {res['load_average_start']:.1f} at the start and "
        f"{res['load_average_end']:.1f} at the end.",
        "",
        "## Ground (vx 0.5 m/s, blind)",
        "",
        "| scene | falls / seeds | min knee margin [deg] | swing clearance [m] |",
        "|---|---|---|---|",
    ]
    for scene in SCENES:
        f, n = _falls(res["ground"], "terrain", scene)
        rr = [r for r in res["ground"] if r["terrain"] == scene]
        knee = min(r["min_knee_margin_deg"] for r in rr)
        clr = np.nanmean([r["foot_clearance_m"] or np.nan for r in rr])
        lines.append(f"| {scene} | {f}/{n} | {knee:.1f} | {clr:.3f} |")
    ss = res["stop_start"]
    lines += [
        "",
        "## Stop and start",
        "",
        f"A zero command after 3 s at 0.4 m/s: all four feet planted {ss['stop_s']:.2f} s "
        f"later; a new command at 5 s: the first lift-off {ss['start_s']:.2f} s later (gait "
        f"cycle {ss['gait_cycle_s']:.2f} s). Planted (from 0.5 s after the stop to the new "
        f"command) the feet moved {1e3 * ss['feet_drift_planted_m']:.1f} mm and the base ended "
        f"at {ss['base_speed_planted_m_s']:.3f} m/s.",
    ]
    lines += [
        "",
        "## Velocity kicks during a 0.5 m/s trot (ten phases of the cycle)",
        "",
        "| kick | falls / seeds |",
        "|---|---|",
    ]
    for name in KICKS:
        f, n = _falls(res["kicks"], "kick", name)
        lines.append(f"| {name} | {f}/{n} |")
    lines += [
        "",
        "## Carrying 0.5 kg at 0.3 m/s across each scene",
        "",
        "| scene | fell | box held |",
        "|---|---|---|",
    ]
    for r in res["carry"]:
        lost = (
            ""
            if r["payload_lost_at_s"] is None
            else f" (slid out at {r['payload_lost_at_s']:.1f} s)"
        )
        lines.append(f"| {r['terrain']} | {r['fell']} | {r['payload_held']}{lost} |")
    rg = res["range"]
    lines += [
        "",
        "## Range schedule (the controller's limits)",
        "",
        f"Limits: vx +-{res['limits'][0]:g} m/s, vy +-{res['limits'][1]:g} m/s, wz "
        f"+-{res['limits'][2]:g} rad/s. Schedule ({rg['schedule'][1]['t_s']:g} s per step): "
        + ", ".join(f"({s['vx']:g}, {s['vy']:g}, {s['wz']:g})" for s in rg["schedule"])
        + ".",
        "",
        "| axis | RMS error | RMS command | relative |",
        "|---|---|---|---|",
    ]
    for k in ("vx", "vy", "wz"):
        rel = rg["relative_rms"][k]
        lines.append(
            f"| {k} | {rg['rms_velocity_error'][k]:.3f} | {rg['rms_command'][k]:.3f} | "
            f"{'-' if rel is None else f'{100 * rel:.1f} %'} |"
        )
    lines += ["", f"Fell: {rg['fell']}. Top speed reached: {rg['top_speed_m_s']:.2f} m/s."]
    sk = res["soak"]
    mem = sk.get("memory") or {}
    lines += [
        "",
        "## Soak",
        "",
        f"{sk['simulated_s'] / 60:.1f} simulated minutes (random commands every 2 s, a random "
        f"kick of up to {SOAK_KICK_M_S} m/s every 10 s, 3 m flat / rough tiles): fell {sk['fell']}"
        + ("" if sk["fall_time_s"] is None else f" at {sk['fall_time_s']:.1f} s")
        + f", walked {sk['distance_m']:.0f} m, memory {json.dumps(mem)}, "
        f"real-time factor {sk['realtime_factor']:.1f}x.",
    ]
    lines += [
        "",
        "## Cost",
        "",
        f"Controller per 50 Hz tick: p50 {c['controller_ms_p50']:.3f} ms, p99 "
        f"{c['controller_ms_p99']:.3f} ms. Walking {c['walk_rtf']:.1f}x real time against bare "
        f"physics {c['bare_physics_rtf']:.1f}x in the same run: "
        f"{c['walk_rtf'] / c['bare_physics_rtf']:.2f} of it.",
        "",
        f"Cost of transport against speed: `{res.get('figure', 'walk_range_cot.png')}`.",
        "",
        "| robot | vx cmd | achieved | cost of transport |",
        "|---|---|---|---|",
    ]
    for r in res["cot"]:
        lines.append(
            f"| {r['robot']} | {r['vx']:g} | {r['achieved']:.2f} | "
            f"{r['cost_of_transport']:.2f}{' (fell)' if r['fell'] else ''} |"
        )
    lines.append("")
    return "\n".join(lines)


def run_suite(realism: str, quick: bool, soak_minutes: float, out: Path | None = None) -> dict:
    """Every section above on one realism level; writes the json, md and figure; returns res."""
    REALISM["level"] = realism
    name = "walk_range" if realism == "ideal" else f"walk_range_{realism}"
    out = out or Path(__file__).parent / "results" / name
    seeds = range(2) if quick else range(10)
    res = {
        "command": "PYTHONPATH=. python analysis/bench_walk_range.py"
        + (" --quick" * quick)
        + f" --realism {realism}",
        "realism": realism,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "load_average_start": os.getloadavg()[0],
        "cpus": os.cpu_count(),
        "limits": CommandLimits().as_array().tolist(),
    }
    res["cost"] = cost(10.0 if quick else 60.0)
    res["ground"] = ground(seeds)
    res["kicks"] = kicks(seeds)
    res["stop_start"] = stop_start()
    res["carry"] = carrying()
    res["range"] = range_run(2.0 if quick else 4.0)
    res["soak"] = soak(0.5 if quick else soak_minutes)
    res["cot"] = cot_curve(
        (0.2, 0.4, 0.6) if quick else (0.1, 0.2, 0.3, 0.4, 0.5, 0.6),
        4.0 if quick else 8.0,
    )
    res["load_average_end"] = os.getloadavg()[0]
    res["figure"] = f"{out.name}_cot.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(res, indent=1, default=float))
    out.with_suffix(".md").write_text(_md(res))
    _figure(res["cot"], out.parent / f"{out.name}_cot.png")
    return res


def peer_row(res: dict) -> str:
    """Ours as a row of the peers' table (commands, ground, pushes), from this suite's run."""
    lim = res["limits"]
    passed = [scene for scene in SCENES if _falls(res["ground"], "terrain", scene)[0] == 0]
    kicks = ", ".join(
        f"{name} {n - f}/{n}" for name in KICKS for f, n in [_falls(res["kicks"], "kick", name)]
    )
    return (
        f"| ours ({res['realism']} state, {res['date'][:10]}) | {lim[0]:g} / {lim[1]:g} / "
        f"{lim[2]:g} | blind, no fall in {len(res['ground']) // len(SCENES)} seeds each: "
        f"{', '.join(passed) or 'none'} | kicks survived: "
        f"{kicks} |"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="default analysis/results/walk_range[_<realism>]")
    ap.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    ap.add_argument("--realism", default="ideal", choices=REALISM_LEVELS)
    ap.add_argument("--soak-minutes", type=float, default=30.0)
    args = ap.parse_args(argv)
    out = Path(args.out) if args.out else None
    res = run_suite(args.realism, args.quick, args.soak_minutes, out)
    print(_md(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
