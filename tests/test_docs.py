"""Every Python block of README.md and docs/*.md runs as printed.

The marker convention (write it on the line right before the opening fence):

    <!-- doc: name=setup -->              names the block that follows
    <!-- doc: after=setup -->             runs the named block(s) of the same page first
    <!-- doc: name=ik after=setup,more --> both; `after` is transitive

Without a marker a block runs on its own. Each block (with the blocks it follows, in order) runs
in a fresh interpreter in an empty temporary folder, so relative output paths land there and a
block cannot lean on state the page does not show. `sh` blocks are not run here; the commands
they show are exercised by the CLI tests.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_FENCE = re.compile(r"^```(\w*)\s*$")
_MARK = re.compile(r"^<!--\s*doc:(.*?)-->\s*$")


def python_blocks(page: Path) -> list[dict]:
    """The page's ```python blocks in order: {line, code, name, after}."""
    blocks, lines = [], page.read_text().splitlines()
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m or not m.group(1):
            i += 1
            continue
        lang, start = m.group(1), i
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        if lang == "python":
            opts = {}
            mark = _MARK.match(lines[start - 1]) if start else None
            if mark:
                for item in mark.group(1).split():
                    key, _, value = item.partition("=")
                    assert key in ("name", "after") and value, f"{page.name}:{start}: {item!r}"
                    opts[key] = value
            blocks.append(
                {
                    "line": start + 1,
                    "code": "\n".join(lines[start + 1 : j]),
                    "name": opts.get("name"),
                    "after": [a for a in opts.get("after", "").split(",") if a],
                }
            )
        i = j + 1
    return blocks


def program(page: Path, block: dict) -> str:
    """The block's code preceded by every block it follows (transitively, each once, in order)."""
    named = {b["name"]: b for b in python_blocks(page) if b["name"]}
    order: list[dict] = []

    def visit(b, path=()):
        for name in b["after"]:
            assert name in named, f"{page.name}:{b['line']}: no block named {name!r}"
            assert name not in path, f"{page.name}: cycle through {name!r}"
            visit(named[name], (*path, name))
        if all(o is not b for o in order):
            order.append(b)

    visit(block)
    return "\n\n".join(b["code"] for b in order)


CASES = [(page, b) for page in PAGES for b in python_blocks(page)]


def test_the_pages_have_python_blocks_and_valid_markers():
    assert (ROOT / "README.md") in {p for p, _ in CASES}
    for page in PAGES:
        text = page.read_text()
        assert text.count("<!-- doc:") == sum(1 for ln in text.splitlines() if _MARK.match(ln)), (
            page.name
        )
        for b in python_blocks(page):
            program(page, b)  # every `after` names a block of the same page


@pytest.mark.parametrize(
    "page, block", CASES, ids=[f"{p.relative_to(ROOT)}:{b['line']}" for p, b in CASES]
)
@pytest.mark.slow
def test_block_runs(page, block, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.update(PYTHONPATH=str(ROOT), MUJOCO_GL="egl")
    res = subprocess.run(
        [sys.executable, "-c", program(page, block)],
        cwd=tmp_path,
        env=env,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, (
        f"{page.relative_to(ROOT)} line {block['line']}:\n{res.stderr[-3000:]}"
    )


def calfarm_lines(page: Path) -> list[str]:
    """The `calfarm ...` command lines of the page's sh blocks, comments removed, without the
    ones that show placeholders ([--opt], a|b, X Y Z)."""
    out, inside = [], False
    text = page.read_text().replace("\\\n", " ")  # join continued lines
    for line in text.splitlines():
        if line.startswith("```"):
            inside = line.strip() == "```sh"
            continue
        cmd = line.split("#")[0].strip()
        if inside and cmd.startswith("calfarm") and not any(c in cmd for c in "[]|<>…"):
            if " X Y Z" not in cmd:
                out.append(cmd)
    return out


def test_every_calfarm_command_shown_parses():
    import shlex

    from calfarm_kin.cli import build_parser, simulate
    from calfarm_kin.cli.common import reject_inapplicable

    shown = [(page, cmd) for page in PAGES for cmd in calfarm_lines(page)]
    assert len(shown) > 20
    for page, cmd in shown:
        try:
            args = build_parser().parse_args(shlex.split(cmd)[1:])
        except SystemExit as exc:
            raise AssertionError(f"{page.name}: `{cmd}` does not parse") from exc
        if args.command == "simulate":  # and takes only options its scenario takes
            reject_inapplicable(
                args, args.scenario, simulate._SPECIFIC, simulate.SCENARIOS[args.scenario]
            )


def test_relative_links_resolve():
    for page in PAGES:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" in target:
                continue
            assert (page.parent / target).exists(), f"{page.name}: broken link {target}"
