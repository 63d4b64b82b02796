"""Every figure file the README and docs/ name exists, parses and says when, where and how it
was measured;
the generated performance page is exactly what those files give."""

import json
import re
from pathlib import Path

from conftest import load_analysis

ROOT = Path(__file__).resolve().parents[2]


PAGE = ROOT / "docs" / "performance.md"


def _named_files():
    text = "\n".join(
        p.read_text() for p in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    )
    return sorted(set(re.findall(r"analysis/results/[\w.-]+\.(?:json|md)", text)))


def test_readme_names_results_files_that_exist_and_parse():
    names = _named_files()
    assert any(n.endswith(".json") for n in names), "the README quotes no results file"
    for name in names:
        path = ROOT / name
        assert path.is_file(), f"README names {name}, which does not exist"
        if path.suffix == ".json":
            doc = json.loads(path.read_text())
            for key in ("name", "date", "command", "machine", "headline", "data"):
                assert key in doc, f"{name} lacks {key!r}"
            assert doc["headline"], f"{name} has no headline figures"
            for row in doc["headline"]:
                assert isinstance(row["value"], (int, float)) and row["metric"]
                assert isinstance(row["unit"], str) and isinstance(row["goal"], str)
        else:
            assert path.read_text().startswith("# "), f"{name} is not a Markdown report"


def test_readme_performance_block_is_generated_from_the_files():
    tables = load_analysis("readme_tables")
    assert "docs/performance.md" in (ROOT / "README.md").read_text()
    text = PAGE.read_text()
    start, stop = text.index(tables.BEGIN), text.index(tables.END) + len(tables.END)
    assert text[start:stop] == tables.block(), "stale: run python analysis/readme_tables.py"


def test_readme_paper_block_is_generated_from_the_files():
    tables = load_analysis("readme_tables")
    text = (ROOT / "README.md").read_text()
    start = text.index(tables.PAPER_BEGIN)
    stop = text.index(tables.PAPER_END) + len(tables.PAPER_END)
    block = tables.paper_block()
    assert text[start:stop] == block, "stale: run python analysis/readme_tables.py"
    assert "| grasp |" in block and "| 30 mm |" in block, "task or depth-noise table missing"


def test_every_benchmark_is_rerun_by_make_bench():
    make = (ROOT / "Makefile").read_text()
    bench = make[make.index("\nbench:") :]
    bench = bench[: bench.index("\n\n")]
    for script in (
        "bench_ik.py",
        "bench_fk.py",
        "bench_sim.py",
        "bench_workspace.py",
        "wholebody.py",
        "readme_tables.py",
    ):
        assert script in bench or ("bench_*.py" in bench and script.startswith("bench_")), script


def test_study_reports_are_written_by_their_scripts():
    """The depth-noise and task-success Markdown reports come from the scripts' own writers,
    from the committed JSON: a title, one row per level or task, every failure named."""
    dn = load_analysis("depth_noise")
    doc = json.loads((ROOT / "analysis/results/depth_noise.json").read_text())
    text = dn.markdown(doc, ["--samples", "20"])
    assert text.startswith("# Depth-noise study")
    assert text.count("\n| ") == 1 + len(doc["levels"])
    for lv in doc["levels"]:
        for phase in lv["failure_phases"]:
            assert phase in text
    ts = load_analysis("task_success")
    rows = json.loads((ROOT / "analysis/results/task_success.json").read_text())
    text = ts.markdown(rows, ["--trials", "20"])
    assert text.startswith("# Task success") and text.count("\n| ") == 1 + len(rows)
    for r in rows:
        for seed in r["failures"]:
            assert f"{seed}:" in text


def test_robot_page_measured_block_is_generated_from_the_files():
    """docs/robot.md's figures on measured state beside the truth's come from the results."""
    tables = load_analysis("readme_tables")
    text = (ROOT / "docs" / "robot.md").read_text()
    start = text.index(tables.ROBOT_BEGIN)
    stop = text.index(tables.ROBOT_END) + len(tables.ROBOT_END)
    block = tables.robot_block()
    assert text[start:stop] == block, "stale: run python analysis/readme_tables.py"
    assert "nominal state" in block and "| nominal |" in block, "no measured-state figures"
