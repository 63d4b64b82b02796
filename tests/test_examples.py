"""The newcomer's examples run as printed in their docstrings."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize(
    "script, expect", [("quickstart.py", "IK success True"), ("bimanual_lift.py", "success")]
)
def test_example_runs(script, expect):
    res = subprocess.run(
        [sys.executable, str(ROOT / "examples" / script)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert res.returncode == 0, res.stderr
    assert expect in res.stdout
    assert "four feet True" in res.stdout or script != "quickstart.py"
