"""Periodic gait schedule: which feet are in stance at time t, and how far each swing has gone."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from calfarm_kin.errors import CalfarmError
from calfarm_kin.locomotion.params import loco_param

__all__ = ["GaitSchedule", "trot", "carry_trot", "stand"]


@dataclass(frozen=True)
class GaitSchedule:
    """Per-leg phase offsets (FL, FR, RL, RR) in cycles, a period and a duty factor.

    A leg is in stance for the first `duty` of its own cycle and in swing for the rest.
    """

    name: str
    period_s: float
    duty: float
    offsets: tuple[float, float, float, float]

    def __post_init__(self) -> None:
        if not self.period_s > 0:
            raise CalfarmError(f"gait period_s must be > 0, got {self.period_s!r}")
        if not 0.0 < self.duty <= 1.0:
            raise CalfarmError(f"gait duty must be in (0, 1], got {self.duty!r}")

    @property
    def stance_s(self) -> float:
        return self.duty * self.period_s

    @property
    def swing_s(self) -> float:
        return (1.0 - self.duty) * self.period_s

    def _phases(self, t_s: float) -> list[float]:
        """The legs' phases as floats (Python's float % is np.mod's floor modulo: the same
        values; scalar arithmetic since the walker asks several times every tick)."""
        cycles = t_s / self.period_s
        return [(cycles + o) % 1.0 for o in self.offsets]

    def leg_phase(self, t_s: float) -> NDArray[np.float64]:
        """(4,) phase of each leg's own cycle in [0, 1)."""
        return np.array(self._phases(t_s))

    def in_stance(self, t_s: float) -> NDArray[np.bool_]:
        """(4,) bools: stance now."""
        end = self.duty - 1e-9
        return np.array([ph < end for ph in self._phases(t_s)])

    def swing_progress(self, t_s: float) -> NDArray[np.float64]:
        """(4,) progress through the swing in [0, 1] (0 for stance legs)."""
        if self.duty >= 1.0:
            return np.zeros(4)
        duty, end = self.duty, self.duty - 1e-9
        out = []
        for ph in self._phases(t_s):
            s = (ph - duty) / (1.0 - duty)
            out.append(0.0 if ph < end else min(max(s, 0.0), 1.0))
        return np.array(out)

    def stance_remaining_s(self, t_s: float) -> NDArray[np.float64]:
        """(4,) time left in the current stance (0 for swing legs)."""
        end = self.duty - 1e-9
        return np.array(
            [(self.duty - ph) * self.period_s if ph < end else 0.0 for ph in self._phases(t_s)]
        )

    def swing_remaining_s(self, t_s: float) -> NDArray[np.float64]:
        """(4,) time left in the current swing (0 for stance legs)."""
        end = self.duty - 1e-9
        return np.array(
            [0.0 if ph < end else (1.0 - ph) * self.period_s for ph in self._phases(t_s)]
        )


def trot(*, period_s: float | None = None) -> GaitSchedule:
    """Diagonal pairs FL+RR and FR+RL alternate, duty 0.5."""
    period = loco_param("gait_period_s") if period_s is None else period_s
    return GaitSchedule("trot", period, loco_param("duty_factor"), (0.0, 0.5, 0.5, 0.0))


def carry_trot() -> GaitSchedule:
    """The slower trot used while a gripper holds a payload (`carry_gait_period_s`)."""
    return trot(period_s=loco_param("carry_gait_period_s"))


def stand() -> GaitSchedule:
    """All four feet in stance all the time."""
    return GaitSchedule("stand", 1.0, 1.0, (0.0, 0.0, 0.0, 0.0))
