"""Design sweep: the workspace metrics over a grid of design-table values, one job per variant.

Answers "what does 1 cm more tube buy, and what does it cost": each variant's URDF is generated
with the swept values overriding the table (which stays untouched), its workspace is sampled
with collision checks, and the table (CSV, JSON) and metric maps mark the paper's design.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calfarm_kin.campaign.jobs import workspace_variant_job
from calfarm_kin.campaign.runner import CampaignResult, Job, run_campaign
from calfarm_kin.design import PARAMETERS, param
from calfarm_kin.errors import CalfarmError

__all__ = [
    "SWEEPABLE",
    "METRICS",
    "ParamRange",
    "parse_param",
    "sweep_jobs",
    "SweepResult",
    "run_sweep",
    "write_sweep",
]

# Parameters that reach the workspace only through the generated URDF. The stance, hold pose and
# gripper opening are also read by the model itself, so a URDF override would not change them.
_NOT_SWEEPABLE = {
    "stance_hip_rad",
    "stance_thigh_rad",
    "stance_calf_rad",
    "hold_pitch_rad",
    "hold_yaw_rad",
    "gripper_opening_max_m",
    "slide_effort_n",
    "slide_velocity_m_s",
    "servo_effort_nm",
    "servo_velocity_rad_s",
    "gripper_effort_n",
    "gripper_velocity_m_s",
}
SWEEPABLE = tuple(p.name for p in PARAMETERS if p.name not in _NOT_SWEEPABLE)

# metric key -> (label, scale to the plotted unit)
METRICS = {
    "pinch_height_min_m": ("lowest pinch point [m]", 1.0),
    "pinch_height_max_m": ("highest pinch point [m]", 1.0),
    "overlap_volume_m3": ("centreline overlap [cm$^3$]", 1e6),
    "trunk_mount_reach_ratio": ("trunk-mount reach ratio", 1.0),
    "added_mass_kg": ("added mass (both arms) [kg]", 1.0),
    "collision_free_fraction": ("collision-free fraction", 1.0),
}


@dataclass(frozen=True)
class ParamRange:
    """`n` evenly spaced values of design parameter `name` from `lo` to `hi` (both included)."""

    name: str
    lo: float
    hi: float
    n: int

    def values(self) -> list[float]:
        return [float(v) for v in np.linspace(self.lo, self.hi, self.n)]

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "lo": self.lo,
            "hi": self.hi,
            "n": self.n,
            "paper_value": param(self.name),
        }


def parse_param(text: str) -> ParamRange:
    """'NAME=LO:HI:N' (SI units of the design table) -> ParamRange; CalfarmError otherwise."""
    form = "NAME=LO:HI:N, e.g. yaw_to_pinch_reach_m=0.12:0.18:7"
    name, eq, rng = str(text).partition("=")
    parts = rng.split(":")
    if not eq or len(parts) != 3:
        raise CalfarmError(f"--param must look like {form}; got {text!r}")
    name = name.strip()
    if name not in SWEEPABLE:
        raise CalfarmError(
            f"cannot sweep {name!r}; sweepable design parameters: {', '.join(SWEEPABLE)}"
        )
    try:
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise CalfarmError(
            f"--param {text!r}: LO and HI must be numbers and N an integer ({form})"
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or n < 1 or (n > 1 and lo == hi):
        raise CalfarmError(f"--param {text!r}: need finite LO != HI and N >= 1 ({form})")
    if n == 1 and lo != hi:
        raise CalfarmError(f"--param {text!r}: N = 1 needs LO == HI ({form})")
    return ParamRange(name, lo, hi, n)


def sweep_jobs(ranges: list[ParamRange], *, samples: int, seed: int = 0) -> list[Job]:
    """One workspace job per grid point (the same samples seed for every variant, so variants
    differ by their design only)."""
    if not ranges:
        raise CalfarmError("a sweep needs at least one --param NAME=LO:HI:N")
    names = [r.name for r in ranges]
    if len(set(names)) != len(names):
        raise CalfarmError(f"a parameter is swept twice: {names}")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise CalfarmError(f"samples must be a positive integer, got {samples!r}")
    grid = itertools.product(*(r.values() for r in ranges))
    return [
        Job(
            f"variant-{i:04d}",
            workspace_variant_job,
            {"overrides": dict(zip(names, values, strict=True)), "samples": samples, "seed": seed},
        )
        for i, values in enumerate(grid)
    ]


@dataclass
class SweepResult:
    """Rows (swept values + metrics, or the error) in grid order, the ranges, the campaign."""

    ranges: list[ParamRange]
    rows: list[dict]
    campaign: CampaignResult
    samples: int

    def to_dict(self) -> dict:
        return {
            "ranges": [r.to_dict() for r in self.ranges],
            "samples_per_arm": self.samples,
            "paper_design": {r.name: param(r.name) for r in self.ranges},
            "metrics": list(METRICS),
            "rows": self.rows,
            "campaign": self.campaign.to_dict(),
        }


def run_sweep(
    ranges: list[ParamRange],
    *,
    samples: int = 5000,
    seed: int = 0,
    workers: int = 1,
    address: str | None = None,
    out_dir=None,
    resume: bool = False,
    progress: bool = True,
) -> SweepResult:
    """Run the grid of variants (results appended to out_dir/results.jsonl) and tabulate."""
    jobs = sweep_jobs(ranges, samples=samples, seed=seed)
    path = None if out_dir is None else Path(out_dir) / "results.jsonl"
    res = run_campaign(
        jobs,
        workers=workers,
        address=address,
        results_path=path,
        resume=resume,
        progress=progress,
        desc="sweep",
    )
    rows = []
    for rec in res.records:
        row = dict(rec.params["overrides"])
        if rec.ok:
            row.update({k: rec.result.get(k) for k in METRICS})
            row["raw_pinch_height_min_m"] = rec.result.get("raw_pinch_height_min_m")
            row["raw_pinch_height_max_m"] = rec.result.get("raw_pinch_height_max_m")
            row["error"] = None
        else:
            row.update({k: None for k in METRICS})
            row["error"] = rec.error
        rows.append(row)
    out = SweepResult(list(ranges), rows, res, samples)
    if out_dir is not None:
        write_sweep(out, out_dir)
    return out


def write_sweep(result: SweepResult, out_dir) -> dict[str, Path]:
    """sweep.csv, sweep.json, summary.json and sweep_maps.png in out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "csv": out / "sweep.csv",
        "json": out / "sweep.json",
        "summary": out / "summary.json",
        "figure": out / "sweep_maps.png",
    }
    cols = list(result.rows[0]) if result.rows else []
    with open(paths["csv"], "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        w.writerows({k: ("" if v is None else v) for k, v in r.items()} for r in result.rows)
    paths["json"].write_text(json.dumps(result.to_dict(), indent=2) + "\n")
    summary = dict(
        result.campaign.to_dict(), kind="sweep", ranges=[r.to_dict() for r in result.ranges]
    )
    paths["summary"].write_text(json.dumps(summary, indent=2) + "\n")
    plot_sweep(result, paths["figure"])
    return paths


def _grid(result: SweepResult, key: str) -> np.ndarray:
    """Metric `key` on the grid of the first two swept parameters; further parameters are taken
    at the grid value nearest the paper's design."""
    ranges = result.ranges
    vals = [np.array(r.values()) for r in ranges]
    fixed = {
        r.name: v[int(np.argmin(np.abs(v - param(r.name))))]
        for r, v in zip(ranges[2:], vals[2:], strict=True)
    }
    shape = (len(vals[0]), len(vals[1]) if len(vals) > 1 else 1)
    grid = np.full(shape, np.nan)
    for row in result.rows:
        if any(not math.isclose(row[n], x) for n, x in fixed.items()):
            continue
        idx = tuple(
            int(np.argmin(np.abs(v - row[r.name])))
            for r, v in zip(ranges[:2], vals[:2], strict=True)
        )
        idx = idx if len(idx) == 2 else (idx[0], 0)
        value = row.get(key)
        grid[idx] = np.nan if value is None else value * METRICS[key][1]
    return grid


def plot_sweep(result: SweepResult, path) -> None:
    """One panel per metric: a line over one swept parameter, or a map over the first two; the
    paper's design is marked with a star (or a dashed line)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ranges = result.ranges
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    for ax, key in zip(axes.ravel(), METRICS, strict=True):
        label = METRICS[key][0]
        grid = _grid(result, key)
        x = np.array(ranges[0].values())
        px = param(ranges[0].name)
        if len(ranges) == 1 or ranges[1].n == 1:
            ax.plot(x, grid[:, 0], "o-")
            ax.axvline(px, color="C3", ls="--", label="paper design")
            ax.set_ylabel(label)
            ax.legend(fontsize=7)
        else:
            y = np.array(ranges[1].values())
            im = ax.pcolormesh(x, y, grid.T, shading="nearest", cmap="viridis")
            fig.colorbar(im, ax=ax, label=label)
            ax.plot(
                px,
                param(ranges[1].name),
                marker="*",
                ms=16,
                color="red",
                mec="white",
                label="paper design",
            )
            ax.set_ylabel(ranges[1].name)
            ax.legend(fontsize=7, loc="upper right")
        ax.set_xlabel(ranges[0].name)
        ax.set_title(label, fontsize=9)
    extra = ", ".join(f"{r.name} at the grid value nearest {param(r.name):g}" for r in ranges[2:])
    fig.suptitle(
        f"design sweep: {len(result.rows)} variants, {result.samples} collision-checked "
        f"samples per arm" + (f" ({extra})" if extra else ""),
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
