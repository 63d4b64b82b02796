"""A short walk on the walker's fast path (closed-form leg IK, cached balance QP) tracks and
stands: 3 s at vx 0.3 m/s on the simulator's truth."""

from calfarm_kin.locomotion import run
from calfarm_kin.locomotion.controller import ModelBasedWalker
from calfarm_kin.locomotion.run import WalkOptions, run_walk


def test_short_walk_tracks_within_5_percent_on_the_fast_path(monkeypatch):
    walkers = []

    class Recorded(ModelBasedWalker):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            walkers.append(self)

    monkeypatch.setattr(run, "ModelBasedWalker", Recorded)
    res = run_walk(options=WalkOptions(vx=0.3, duration_s=3.0, realism="ideal"))
    assert not res.fell
    assert abs(res.achieved["vx"] - 0.3) <= 0.05 * 0.3
    assert abs(res.achieved["vy"]) <= 0.05 * 0.3
    (walker,) = walkers
    assert walker.legs.closed_form is not None
    assert len(walker.balance._patterns) == 2  # the trot's two diagonal pairs
