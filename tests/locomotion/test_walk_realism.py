"""`WalkOptions.realism` is applied and recorded: the same walk on ideal, nominal and harsh are
three different runs (each level repeated is the same run, so the difference is the level's),
and the result says which level it ran on. The estimate's accuracy is tests/state."""

from __future__ import annotations

import json

from calfarm_kin.locomotion.run import WalkOptions, run_walk


def _walk(level: str):
    return run_walk(options=WalkOptions(vx=0.4, duration_s=2.0, realism=level))


def _trajectory(res) -> tuple:
    """What a run did (not how long it took): the metrics a level could change."""
    return (
        res.details["distance_m"],
        res.details["energy_j"],
        tuple(sorted(res.achieved.items())),
        res.min_base_height_m,
        res.foot_clearance_m,
    )


def test_each_level_is_its_own_run_and_is_recorded():
    assert WalkOptions().realism == "nominal"  # the walker runs on measured state by default
    runs = {level: _walk(level) for level in ("ideal", "nominal", "harsh")}
    for level, res in runs.items():
        assert not res.fell
        assert res.details["realism"] == level
        assert json.loads(json.dumps(res.to_dict()))["details"]["realism"] == level
    trajectories = {level: _trajectory(res) for level, res in runs.items()}
    assert len(set(trajectories.values())) == 3, trajectories
    # each level repeated is the same run: the differences above are the levels'
    assert _trajectory(_walk("ideal")) == trajectories["ideal"]
    assert _trajectory(_walk("nominal")) == trajectories["nominal"]
