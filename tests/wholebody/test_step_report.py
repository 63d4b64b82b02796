"""WholeBodySolver.step reads as one incremental step: progress and residual so far, no verdict."""

from calfarm_kin.wholebody import WholeBodySolver


def test_a_step_reports_its_progress_not_a_failure(robot):
    solver = WholeBodySolver(robot)
    solver.reset(robot.standing_configuration())
    target = {"left": [0.30, 0.05, 0.08]}
    first = solver.step(target)
    text = first.report()
    assert first.incremental and "whole-body step (incremental" in text
    assert "residual so far" in text and "closer this step" in text
    assert "FAILED" not in text and "iterations" not in text
    assert first.start_residuals_m["left"] > first.target_residuals_m["left"]
    assert first.to_dict()["incremental"] is True
    assert not solver.solve(target).incremental  # a solve is still reported as a solve
