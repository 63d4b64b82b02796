"""What a walk costs the machine, in constant memory: the controller's wall time per tick (a
fixed log-spaced histogram) and the process's memory (sampled every few simulated seconds)."""

from __future__ import annotations

import bisect
import itertools
import math
import os
import sys
from typing import Any

__all__ = ["LogHistogram", "MemoryWatch", "rss_mb", "max_rss_mb"]


class LogHistogram:
    """Durations [s] in fixed log-spaced bins from `lo_s` to `hi_s`, `per_decade` bins a decade
    (100: each bin 2.3 % wide), plus one bin below and one above: constant memory however many
    are added. Percentiles are a bin's geometric centre, so within 1.2 % of the exact order
    statistic (never above the largest duration seen, which p100 is); the maximum and the mean
    are exact."""

    def __init__(self, lo_s: float = 1e-6, hi_s: float = 1.0, per_decade: int = 100) -> None:
        self.lo_s, self.per_decade = lo_s, per_decade
        self._log_lo = math.log10(lo_s)
        self.n_bins = int(round(math.log10(hi_s / lo_s) * per_decade))
        self.counts = [0] * (self.n_bins + 2)  # [below lo_s, the bins..., at or above hi_s]
        self.n = 0
        self.total_s = 0.0
        self.max_s = 0.0

    def add(self, dt_s: float) -> None:
        if dt_s >= self.lo_s:
            i = min(int((math.log10(dt_s) - self._log_lo) * self.per_decade) + 1, self.n_bins + 1)
        else:
            i = 0
        self.counts[i] += 1
        self.n += 1
        self.total_s += dt_s
        if dt_s > self.max_s:
            self.max_s = dt_s

    def percentile(self, p: float) -> float:
        """The p-th percentile [s] (p in [0, 100]); NaN when nothing was added."""
        if self.n == 0:
            return math.nan
        rank = max(1, math.ceil(p / 100.0 * self.n))  # the rank-th smallest duration
        if rank >= self.n:
            return self.max_s
        i = bisect.bisect_left(list(itertools.accumulate(self.counts)), rank)  # its bin
        if i == 0:
            return min(self.lo_s, self.max_s)
        if i == self.n_bins + 1:
            return self.max_s
        centre = 10.0 ** (self._log_lo + (i - 0.5) / self.per_decade)
        return min(centre, self.max_s)

    def summary_ms(self) -> dict[str, Any]:
        """p50, p99, max and mean in milliseconds, and the count."""
        mean = self.total_s / self.n if self.n else math.nan
        return {
            "p50": 1e3 * self.percentile(50),
            "p99": 1e3 * self.percentile(99),
            "max": 1e3 * self.max_s if self.n else math.nan,
            "mean": 1e3 * mean,
            "ticks": self.n,
        }


def rss_mb() -> float | None:
    """The process's resident set now [MB] (Linux's /proc; None elsewhere)."""
    try:
        with open("/proc/self/statm", "rb") as fh:
            pages = int(fh.read().split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


def max_rss_mb() -> float | None:
    """The process's largest resident set so far [MB] (getrusage; None where there is none)."""
    try:
        import resource
    except ImportError:  # pragma: no cover - Windows
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 1e6 if sys.platform == "darwin" else peak * 1024 / 1e6  # bytes / KiB


class MemoryWatch:
    """The process's memory every `every_s` simulated seconds (`sample` per tick is one float
    comparison otherwise): RSS and peak RSS after the first simulated minute and at the end, and
    how much each grew in between (a walk in constant memory grows by ~0 after its first
    minute; before it, the imports, the model and the caches settle)."""

    FIRST_MINUTE_S = 60.0

    def __init__(self, every_s: float = 10.0) -> None:
        self.every_s = every_s
        self.next_s = 0.0
        self.at_60s: tuple[float | None, float | None] | None = None
        self.rss_peak: float | None = None  # the largest RSS sampled after the first minute

    def sample(self, t_s: float) -> None:
        """At simulated time t_s [s] of the run."""
        if t_s < self.next_s:
            return
        self.next_s += self.every_s * (1 + math.floor((t_s - self.next_s) / self.every_s))
        self._take(t_s)

    def _take(self, t_s: float) -> tuple[float | None, float | None]:
        now = (rss_mb(), max_rss_mb())
        if self.at_60s is None:
            if t_s >= self.FIRST_MINUTE_S - 1e-9:
                self.at_60s = now
        elif now[0] is not None:
            self.rss_peak = now[0] if self.rss_peak is None else max(self.rss_peak, now[0])
        return now

    def summary(self, t_end_s: float) -> dict[str, Any]:
        """The figures at the end of a run of t_end_s simulated seconds (None where unknown, and
        the 60 s ones on a shorter run)."""
        end = self._take(t_end_s)
        at = self.at_60s or (None, None)

        def growth(a: float | None, b: float | None) -> float | None:
            return None if a is None or b is None else b - a

        return {
            "sampled_every_s": self.every_s,
            "rss_mb_at_60s": at[0],
            "rss_mb_end": end[0],
            "rss_growth_after_60s_mb": growth(at[0], self.rss_peak),
            "max_rss_mb_at_60s": at[1],
            "max_rss_mb_end": end[1],
            "max_rss_growth_after_60s_mb": growth(at[1], end[1]),
        }
