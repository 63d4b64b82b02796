import json
import subprocess
import sys

from calfarm_kin.cli import main


def test_info_text(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "FL_arm_slide_joint" in out and "prismatic" in out
    assert "arm base" in out and "0.1800" in out


def test_info_json(capsys):
    assert main(["info", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    names = [j["name"] for j in data["joints"]]
    assert "FR_arm_yaw_joint" in names
    assert abs(data["stance"]["left_arm_base_m"][2] - 0.18) < 0.01
    assert abs(data["stance"]["lowest_foot_point_m"]) < 1e-3
    assert data["total_mass_kg"] > 15


def test_console_entry_point_runs():
    res = subprocess.run(
        [sys.executable, "-m", "calfarm_kin.cli", "info", "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(res.stdout)["nq"] == 27
