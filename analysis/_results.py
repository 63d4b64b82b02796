"""Where every benchmark script writes its numbers: analysis/results/<name>.json and <name>.md.

Each file carries the machine, the date and the command that produced it, and a `headline` list
(metric, value, unit, goal, met) that `analysis/readme_tables.py` turns into the README's
performance section, so no figure there is typed by hand.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import shlex
import sys
from pathlib import Path

__all__ = [
    "RESULTS_DIR",
    "machine",
    "headline",
    "write_results",
    "load_results",
    "paper_range",
]

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def machine() -> dict:
    """CPU model, logical cores, memory, OS and Python of this machine."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem_gb = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem_gb = round(int(line.split()[1]) / 2**20, 1)
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "memory_gb": mem_gb,
        "os": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
    }


def headline(metric: str, value: float, unit: str, goal: str = "", met: bool | None = None) -> dict:
    """One row of the README table: `goal` like '>= 40'; `met` None when there is no goal."""
    return {
        "metric": metric,
        "value": float(value),
        "unit": unit,
        "goal": goal,
        "met": None if met is None else bool(met),
    }


def _command(argv) -> str:
    script = Path(sys.argv[0])
    try:
        script = script.resolve().relative_to(Path(__file__).resolve().parent.parent)
    except ValueError:
        pass
    return " ".join(["python", str(script)] + [shlex.quote(a) for a in (argv or [])])


def _fmt(v: float) -> str:
    a = abs(v)
    if a == 0 or 1e-3 <= a < 1e6:
        return f"{v:.4g}" if a < 1000 else f"{v:,.0f}"
    return f"{v:.3g}"


def paper_range(paper, missing: str = "n/a") -> str:
    """The paper's rate as text: [lo, hi] fractions -> "70-74 %", equal ends -> "54 %"."""
    if not paper:
        return missing
    lo, hi = paper
    return f"{lo * 100:.0f} %" if lo == hi else f"{lo * 100:.0f}-{hi * 100:.0f} %"


def headline_table(rows: list[dict]) -> str:
    lines = ["| metric | measured | goal | met |", "|---|---|---|---|"]
    for r in rows:
        met = "" if r["met"] is None else ("yes" if r["met"] else "**no**")
        lines.append(f"| {r['metric']} | {_fmt(r['value'])} {r['unit']} | {r['goal']} | {met} |")
    return "\n".join(lines)


def write_results(
    name: str,
    data: dict,
    headlines: list[dict],
    markdown: str = "",
    argv=None,
    out_dir: Path | str | None = None,
    title: str | None = None,
) -> tuple[Path, Path]:
    """Write <name>.json (data + headline + machine + date + command) and <name>.md."""
    out = Path(out_dir) if out_dir is not None else RESULTS_DIR
    out.mkdir(parents=True, exist_ok=True)
    date = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    meta = {
        "name": name,
        "date": date,
        "command": _command(argv),
        "machine": machine(),
        # the 1-minute load average when the file was written: on a shared machine, wall
        # times grow with it (a load of 8 on 2 cores leaves this job about a quarter core)
        "load_avg_1min": round(os.getloadavg()[0], 2),
    }
    doc = dict(meta, headline=headlines, data=data)
    jp, mp = out / f"{name}.json", out / f"{name}.md"
    jp.write_text(json.dumps(doc, indent=1, default=_jsonable) + "\n")
    m = meta["machine"]
    md = [
        f"# {title or name}",
        "",
        f"Measured {date} on {m['cpu']} ({m['cores']} logical cores, {m['memory_gb']} GB, "
        f"{m['os']}, Python {m['python']}; load average {meta['load_avg_1min']}) by "
        f"`{meta['command']}`.",
        "",
        headline_table(headlines),
        "",
    ]
    if markdown:
        md += [markdown.rstrip(), ""]
    mp.write_text("\n".join(md))
    print(f"wrote {jp} and {mp}")
    return jp, mp


def _jsonable(v):
    try:
        import numpy as np

        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, np.generic):
            return v.item()
    except ImportError:
        pass
    return str(v)


def load_results(name: str, results_dir: Path | str | None = None) -> dict:
    path = (Path(results_dir) if results_dir is not None else RESULTS_DIR) / f"{name}.json"
    return json.loads(path.read_text())
