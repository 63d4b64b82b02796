"""The gait schedule's scalar arithmetic gives the arrays its vectorised numpy form gave, bit for
bit (the form kept here as the oracle)."""

import numpy as np
import pytest

from calfarm_kin.locomotion.gait import GaitSchedule, carry_trot, stand, trot


class _NumpyGait(GaitSchedule):
    """The schedule as it was computed with numpy arrays."""

    def leg_phase(self, t_s):
        return np.mod(t_s / self.period_s + np.asarray(self.offsets), 1.0)

    def in_stance(self, t_s):
        return self.leg_phase(t_s) < self.duty - 1e-9

    def swing_progress(self, t_s):
        if self.duty >= 1.0:
            return np.zeros(4)
        s = (self.leg_phase(t_s) - self.duty) / (1.0 - self.duty)
        return np.clip(s, 0.0, 1.0) * ~self.in_stance(t_s)

    def stance_remaining_s(self, t_s):
        left = (self.duty - self.leg_phase(t_s)) * self.period_s
        return np.where(self.in_stance(t_s), left, 0.0)

    def swing_remaining_s(self, t_s):
        left = (1.0 - self.leg_phase(t_s)) * self.period_s
        return np.where(self.in_stance(t_s), 0.0, left)


_METHODS = ("leg_phase", "in_stance", "swing_progress", "stance_remaining_s", "swing_remaining_s")


@pytest.mark.parametrize(
    "gait",
    [trot(), carry_trot(), stand(), GaitSchedule("odd", 0.37, 0.6, (0.1, 0.35, 0.6, 0.85))],
    ids=lambda g: g.name,
)
def test_scalar_schedule_matches_numpy_bit_for_bit(gait):
    oracle = _NumpyGait(gait.name, gait.period_s, gait.duty, gait.offsets)
    rng = np.random.default_rng(1)
    times = np.concatenate([np.arange(0.0, 30.0, 0.02), rng.uniform(0.0, 1e4, 2000), [-0.3]])
    for t in times.tolist():
        for name in _METHODS:
            got, want = getattr(gait, name)(t), getattr(oracle, name)(t)
            assert got.dtype == want.dtype and got.shape == want.shape, (name, t)
            assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))
