"""`calfarm campaign` and `calfarm sweep`: output folders, bad input named, the walk grid."""

import json

import pytest

from calfarm_kin.arm_design import ARM_DESIGN_FIELDS
from calfarm_kin.campaign.studies import depth_noise_jobs, run_study, wilson
from calfarm_kin.campaign.sweep import SWEEPABLE, parse_param, sweep_jobs
from calfarm_kin.cli import main
from calfarm_kin.design import param
from calfarm_kin.errors import CalfarmError
from calfarm_kin.model import generate_urdf, shipped_urdf_path


@pytest.mark.slow
def test_depth_noise_campaign_writes_its_folder(tmp_path, robot):
    out = tmp_path / "dn"
    assert (
        main(
            [
                "campaign",
                "depth-noise",
                "--placements",
                "1",
                "--samples",
                "2",
                "--levels-mm",
                "0,30",
                "--realism",
                "ideal",  # the noise's share of the p_g error, without the estimator's
                "--out",
                str(out),
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert {"jobs", "failed", "wall_time_s", "workers"} <= set(summary)
    assert (summary["jobs"], summary["failed"], summary["workers"]) == (4, 0, 1)
    levels = {row["sigma_m"]: row for row in summary["study"]["levels"]}
    assert levels[0.0]["trials"] == levels[0.03]["trials"] == 2
    assert levels[0.0]["rate"] == 1.0  # noise-free: the fixed placement works
    # the noise shows in p_g, averaged over the marker's pixels (1.4 mm at 0, 3.7 mm at 30 mm)
    assert levels[0.03]["median_pg_error_m"] > 2 * levels[0.0]["median_pg_error_m"]
    lines = (out / "results.jsonl").read_text().splitlines()
    assert len(lines) == 4
    assert (out / "depth_noise.png").stat().st_size > 0
    # the seeds are the serial study's: 100000 level + 1000 placement + sample
    jobs = depth_noise_jobs(levels_m=(0.0, 0.03), placements=1, samples=2, robot=robot)
    assert [j.params["seed"] for j in jobs] == [0, 1, 100_000, 100_001]


@pytest.mark.slow
def test_walk_campaign_runs_the_grid_and_counts_falls(tmp_path):
    from calfarm_kin.campaign.studies import walk_jobs

    jobs = walk_jobs(
        frictions=(0.4,), payloads_kg=(0.0,), pushes_n=(0.0, 20.0), seeds=1, duration_s=2.5
    )
    assert [j.params["push_n"] for j in jobs] == [0.0, 20.0]
    out = tmp_path / "w"
    assert main(["campaign", "walk", "--seeds", "1", "--duration", "2.5", "--out", str(out)]) == 0
    study = json.loads((out / "walk.json").read_text())
    assert len(study) == 8 and all(r["runs"] == 1 and r["job_errors"] == 0 for r in study)
    assert sum(r["falls"] for r in study) == 0
    assert (out / "walk.png").stat().st_size > 0
    assert main(["campaign", "walk", "--trials", "3", "--out", str(out)]) == 2
    with pytest.raises(CalfarmError, match="campaign kind must be one of"):
        run_study("swim", out_dir=tmp_path)


def test_sweep_parameters_are_checked():
    r = parse_param("yaw_to_pinch_reach_m=0.12:0.18:7")
    assert r.values()[0] == 0.12 and r.values()[-1] == 0.18 and len(r.values()) == 7
    for bad, why in (
        ("yaw_to_pinch_reach_m=0.12:0.18", "FIELD=LO:HI:N"),
        ("wb_dt_s=0:1:3", "not an ArmDesign field"),
        ("arm.yaw_to_pinch_rech_m=0.1:0.2:3", "did you mean 'yaw_to_pinch_reach_m'"),
        ("arm.slide_stroke_m=-0.1:0.2:3", "outside its allowed range"),
        ("arm.pitch_up_limit_rad=-1:0.5:3", "outside its allowed range"),
        ("yaw_to_pinch_reach_m=a:0.18:3", "numbers"),
        ("yaw_to_pinch_reach_m=0.1:0.1:3", "LO != HI"),
    ):
        with pytest.raises(CalfarmError, match=why):
            parse_param(bad)
    assert parse_param("arm.yaw_to_pinch_reach_m=0.12:0.18:7") == r  # the prefixed form
    assert set(SWEEPABLE) == set(ARM_DESIGN_FIELDS)  # every hardware field, nothing else
    jobs = sweep_jobs([r, parse_param("arm_base_inboard_m=0.03:0.04:2")], samples=10)
    assert len(jobs) == 14 and len({j.key for j in jobs}) == 14
    with pytest.raises(CalfarmError, match="twice"):
        sweep_jobs([r, r], samples=10)


def test_urdf_overrides_leave_the_table_alone():
    before = param("yaw_to_pinch_reach_m")
    text = generate_urdf(overrides={"yaw_to_pinch_reach_m": 0.17})
    assert param("yaw_to_pinch_reach_m") == before
    assert 'xyz="0.17 0 -0.035"' in text  # the pinch frame moved
    assert generate_urdf() == shipped_urdf_path().read_text()  # the default is untouched
    with pytest.raises(CalfarmError, match="ArmDesign has no field 'tube_m'"):
        generate_urdf(overrides={"tube_m": 0.1})
    with pytest.raises(CalfarmError, match="finite number"):
        generate_urdf(overrides={"yaw_to_pinch_reach_m": float("nan")})


def test_sweep_cli_writes_table_and_maps(tmp_path):
    out = tmp_path / "sw"
    assert (
        main(
            [
                "sweep",
                "--param",
                "yaw_to_pinch_reach_m=0.14:0.16:2",
                "--param",
                "arm_base_inboard_m=0.03:0.04:2",
                "--samples",
                "200",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    table = json.loads((out / "sweep.json").read_text())
    assert len(table["rows"]) == 4
    assert table["paper_design"] == {"yaw_to_pinch_reach_m": 0.15, "arm_base_inboard_m": 0.035}
    # the added mass is the table's new parts, both arms (independent sum of the datasheet rows)
    parts = [
        "stepper_mass_kg",
        "rail_housing_mass_kg",
        "carriage_mass_kg",
        "servo_mass_kg",
        "servo_mass_kg",
        "gripper_body_mass_kg",
        "finger_mass_kg",
        "finger_mass_kg",
    ]
    assert table["rows"][0]["added_mass_kg"] == pytest.approx(2 * sum(param(p) for p in parts))
    # housing against the calf at 3 cm inboard: nothing collision-free; at 4 cm most is
    by = {(r["yaw_to_pinch_reach_m"], r["arm_base_inboard_m"]): r for r in table["rows"]}
    assert by[(0.14, 0.03)]["collision_free_fraction"] < by[(0.14, 0.04)]["collision_free_fraction"]
    assert by[(0.16, 0.04)]["pinch_height_max_m"] > by[(0.14, 0.04)]["pinch_height_max_m"]
    csv_lines = (out / "sweep.csv").read_text().splitlines()
    assert len(csv_lines) == 5 and csv_lines[0].startswith("yaw_to_pinch_reach_m,")
    assert (out / "sweep_maps.png").stat().st_size > 0
    assert json.loads((out / "summary.json").read_text())["jobs"] == 4
    assert main(["sweep", "--param", "wb_dt_s=0:1:2", "--out", str(tmp_path / "x")]) == 2


def test_wilson_interval():
    lo, hi = wilson(3, 4)
    assert lo < 0.75 < hi
    assert wilson(0, 0) == (0.0, 1.0)


def test_wholebody_job_matches_a_direct_solve(robot):
    """The job analysis/wholebody.py sends to workers solves exactly what solve_wholebody does."""
    import numpy as np

    from calfarm_kin.campaign.jobs import wholebody_target_job
    from calfarm_kin.wholebody import solve_wholebody

    q0 = robot.standing_configuration()
    target = robot.pinch_point(q0, "left") + np.array([0.03, -0.02, -0.03])
    direct = solve_wholebody(robot, {"left": target}, q0)
    job = wholebody_target_job(targets={"left": target.tolist()})
    assert job["success"] == direct.success
    assert np.allclose(job["q"], direct.q, atol=1e-12)
    assert job["target_residuals_m"]["left"] == pytest.approx(direct.target_residuals_m["left"])
    json.dumps(job)  # JSON-safe as a campaign needs


@pytest.mark.slow
def test_task_success_campaign_writes_its_folder(tmp_path):
    out = tmp_path / "ts"
    args = ["campaign", "task-success", "--trials", "1", "--tasks", "grasp", "--out", str(out)]
    assert main([*args, "--realism", "ideal"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    (row,) = summary["study"]
    assert row["task"] == "grasp" and row["trials"] == 1 and row["successes"] == 1
    assert row["all_feet_in_contact"] and row["median_pg_error_m"] < 0.01
    assert row["realism"] == "ideal" and row["estimator"] is None  # the truth: no drift
    assert (out / "task_success.png").stat().st_size > 0
    assert (
        main(
            [
                "campaign",
                "task-success",
                "--trials",
                "1",
                "--tasks",
                "dance",
                "--out",
                str(tmp_path / "bad"),
            ]
        )
        == 2
    )


def test_drift_stats_aggregates_the_runs_estimator_reports():
    from calfarm_kin.campaign.studies import drift_stats

    runs = [
        {
            "walked_m": 1.0,
            "position_error_m": 0.01,
            "max_position_error_m": 0.02,
            "position_error_per_m": 0.01,
            "velocity_rms_m_s": 0.01,
            "yaw_error_rad": 0.0,
        },
        {
            "walked_m": 3.0,
            "position_error_m": 0.03,
            "max_position_error_m": 0.05,
            "position_error_per_m": 0.01,
            "velocity_rms_m_s": 0.03,
            "yaw_error_rad": 0.0,
        },
        {
            "walked_m": 0.0,
            "position_error_m": 0.002,
            "max_position_error_m": 0.002,
            "position_error_per_m": None,
            "velocity_rms_m_s": 0.002,
            "yaw_error_rad": 0.0,
        },
    ]
    s = drift_stats([*runs, None])
    assert s["runs"] == 3
    assert s["max_position_error_m"] == 0.05
    assert s["median_position_error_m"] == 0.01
    assert s["median_error_per_m"] == 0.01 and s["max_error_per_m"] == 0.01
    assert s["mean_walked_m"] == pytest.approx(4.0 / 3.0)
    assert drift_stats([None, None]) is None  # ideal state: nothing estimated
