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
