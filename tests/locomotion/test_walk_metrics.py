"""The walk's metrics in constant memory: the same summary as a recomputation from every tick's
trace (the way the metrics were computed when they kept it), steady-cycle RMS and top speed on a
known schedule, the controller's timing and the memory report."""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest

from calfarm_kin.locomotion.metrics import STEADY_SETTLE_S, WalkMetrics
from calfarm_kin.locomotion.params import loco_param
from calfarm_kin.locomotion.run import WalkOptions, run_walk
from calfarm_kin.locomotion.walk_stats import LogHistogram, MemoryWatch

PERIOD = int(round(loco_param("gait_period_s") * 50))  # ticks per trot cycle at 50 Hz


def _traced_walk(monkeypatch, options: WalkOptions):
    """The walk, and what WalkMetrics.sample saw at every tick."""
    trace = []
    sample = WalkMetrics.sample

    def recording(self, cmd, swing_plan):
        sim = self.sim
        v = sim.v()
        trace.append(
            {
                "t": sim.time_s,
                "measured": sim.time_s >= self.start_s,
                "body": np.array([v[0], v[1], v[5]]),
                "cmd": np.array(cmd, float),
                "feet_z": sim.foot_positions()[:, 2] - self.radius,
                "swing": np.array(swing_plan, bool),
            }
        )
        return sample(self, cmd, swing_plan)

    monkeypatch.setattr(WalkMetrics, "sample", recording)
    return run_walk(options=options), trace


def _cycles(trace):
    """(first tick's time, cycle-mean body velocity, cycle-mean command, ticks) per whole cycle."""
    ticks = [r for r in trace if r["measured"]]
    n = len(ticks) // PERIOD * PERIOD
    out = []
    for c in range(0, n, PERIOD):
        rows = ticks[c : c + PERIOD]
        body = np.array([r["body"] for r in rows]).mean(axis=0)
        cmd = np.array([r["cmd"] for r in rows]).mean(axis=0)
        out.append((rows[0]["t"], body, cmd, rows))
    return out


def _clearance(trace):
    """Each swing's apex, counted when its foot is planned down again (the old per-list way)."""
    peak, was, apexes = np.full(4, -math.inf), np.zeros(4, bool), []
    for r in (r for r in trace if r["measured"]):
        for i in range(4):
            if r["swing"][i]:
                peak[i] = max(peak[i], r["feet_z"][i])
            elif was[i] and np.isfinite(peak[i]):
                apexes.append(peak[i])
                peak[i] = -math.inf
        was = r["swing"].copy()
    return float(np.mean(apexes)), len(apexes)


def test_the_running_sums_give_the_summary_of_the_whole_trace(monkeypatch):
    res, trace = _traced_walk(monkeypatch, WalkOptions(vx=0.3, duration_s=3.0))
    measured = np.array([r["body"] for r in trace if r["measured"]])
    assert len(measured) >= 100
    cycles = _cycles(trace)
    err = np.abs(np.array([b - c for _, b, c, _ in cycles])).mean(axis=0)
    for i, axis in enumerate(("vx", "vy", "wz")):
        assert res.achieved[axis] == pytest.approx(measured.mean(axis=0)[i], rel=1e-12, abs=1e-15)
        assert res.velocity_error[axis] == pytest.approx(err[i], rel=1e-12, abs=1e-15)
    clearance, swings = _clearance(trace)
    assert res.foot_clearance_m == pytest.approx(clearance, rel=1e-12)
    assert res.details["swings_measured"] == swings
    assert res.details["gait_cycles"] == len(cycles)


def _steady(trace, cycles):
    """Which cycles are steady, from the trace alone: no command change from the settle time
    before the cycle to its end (1 s plus the ramp of the last change at 1 m/s^2)."""
    accel = loco_param("cmd_accel_m_s2")
    changes = []  # (tick time, |largest component change|)
    prev = np.zeros(3)
    for r in trace:
        if not np.array_equal(r["cmd"], prev):
            changes.append((r["t"], float(np.max(np.abs(r["cmd"] - prev)))))
            prev = r["cmd"]
    out = []
    for t0, _, _, rows in cycles:
        before = [(t, dv) for t, dv in changes if t <= rows[-1]["t"] + 1e-9]
        t, dv = before[-1] if before else (-math.inf, 0.0)
        out.append(t0 >= t + STEADY_SETTLE_S + dv / accel - 1e-9)
    return out


def test_steady_cycles_rms_and_top_speed_on_a_two_step_schedule(monkeypatch):
    schedule = ({"t_s": 0.0, "vx": 0.3, "vy": 0.0, "wz": 0.0}, {"t_s": 3.0, "vx": 0.1})
    opt = WalkOptions(commands=tuple({"vy": 0.0, "wz": 0.0} | s for s in schedule), duration_s=6.0)
    res, trace = _traced_walk(monkeypatch, opt)
    assert not res.fell
    cycles = _cycles(trace)
    steady = _steady(trace, cycles)
    # 10 cycles from 1 s to 6 s; steady: 1.5-3 s (0.3 m/s settled by 1.3 s) and 4.5-6 s
    # (0.1 m/s settled 1.2 s after the change at 3 s)
    assert len(cycles) == res.details["gait_cycles"] == 10
    assert sum(steady) == res.details["steady_cycles"] == 6
    err = np.array([b - c for (_, b, c, _), s in zip(cycles, steady, strict=True) if s])
    cmd = np.array([c for (_, _, c, _), s in zip(cycles, steady, strict=True) if s])
    for i, axis in enumerate(("vx", "vy", "wz")):
        rms = math.sqrt(np.mean(err[:, i] ** 2))
        assert res.rms_velocity_error[axis] == pytest.approx(rms, rel=1e-9, abs=1e-15)
        rms_cmd = math.sqrt(np.mean(cmd[:, i] ** 2))
        assert res.rms_command[axis] == pytest.approx(rms_cmd, rel=1e-9, abs=1e-15)
    assert res.rms_command["vx"] == pytest.approx(math.sqrt((3 * 0.3**2 + 3 * 0.1**2) / 6))
    assert res.rms_command["vy"] == 0.0 and res.rms_command["wz"] == 0.0
    assert res.rms_velocity_error["vx"] < 0.03  # tracked: relative error under 15 %
    speeds = [math.hypot(b[0], b[1]) for _, b, _, _ in cycles]
    assert res.top_speed_m_s == pytest.approx(max(speeds), rel=1e-12)
    assert res.top_speed_m_s == pytest.approx(0.3, abs=0.03)


def test_no_steady_cycle_means_none_in_the_json():
    res = run_walk(options=WalkOptions(vx=0.3, duration_s=1.5))  # measured from 1 s: one cycle
    d = res.to_dict()
    assert res.details["steady_cycles"] == 0
    assert d["rms_velocity_error"] == {"vx": None, "vy": None, "wz": None}
    assert d["rms_command"]["vx"] is None and d["top_speed_m_s"] is not None


def test_controller_percentiles_and_the_memory_report_are_in_the_result():
    res = run_walk(options=WalkOptions(vx=0.3, duration_s=2.0))
    timing = res.details["controller_ms"]
    assert timing["ticks"] == 100
    assert 0 < res.controller_ms_p50 <= res.controller_ms_p99 <= timing["max"]
    assert timing["p50"] == res.controller_ms_p50 and timing["mean"] > 0
    mem = res.to_dict()["details"]["memory"]
    assert mem["rss_mb_at_60s"] is None and mem["rss_growth_after_60s_mb"] is None  # 2 s run
    assert mem["max_rss_mb_end"] > 10


def test_the_metrics_do_not_grow_with_the_ticks():
    from calfarm_kin.locomotion.legs import nominal_stance
    from calfarm_kin.locomotion.walk_world import load_walking_robot, walking_simulator

    robot = load_walking_robot("calfarm")
    sim = walking_simulator(robot)
    sim.place(nominal_stance(robot))
    metrics = WalkMetrics(sim, foot_radius_m=0.02, period_ticks=PERIOD, start_s=0.0, cmd_accel=1.0)
    cmd, plan = np.array([0.3, 0.0, 0.0]), np.array([True, False, False, True])
    for k in range(2000):
        metrics.sample(cmd, plan if k % 10 < 5 else ~plan)
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for k in range(10000):
        metrics.sample(cmd, plan if k % 10 < 5 else ~plan)
    grown = sum(s.size_diff for s in tracemalloc.take_snapshot().compare_to(before, "filename"))
    tracemalloc.stop()
    assert metrics.ticks == 12000 and metrics.swings > 2000
    assert grown < 20_000  # bytes, over 10 000 ticks: the per-tick lists took > 1 MB


def test_the_log_histogram_percentiles_are_within_a_bin_of_numpys():
    x = np.random.default_rng(0).lognormal(np.log(4e-4), 0.5, 20000)
    hist = LogHistogram()
    for v in x:
        hist.add(float(v))
    for p in (1, 50, 99):
        exact = np.percentile(x, p, method="inverted_cdf")
        assert hist.percentile(p) == pytest.approx(exact, rel=0.012)
    assert hist.percentile(100) == hist.max_s == x.max()
    assert len(hist.counts) == 602 and math.isnan(LogHistogram().percentile(50))
    hist.add(0.0)
    hist.add(7.0)  # below and above the range: counted, the maximum exact
    assert hist.counts[0] == 1 and hist.counts[-1] == 1 and hist.max_s == 7.0


def test_the_memory_watch_samples_every_10_s_and_reports_after_the_first_minute():
    watch = MemoryWatch()
    taken = []
    watch._take = lambda t, take=watch._take: taken.append(round(t)) or take(t)
    for k in range(1, 6001):  # 120 s of 20 ms ticks
        watch.sample(k * 0.02)
    assert taken == list(range(0, 121, 10))  # the first tick, then every 10 s
    s = watch.summary(120.0)
    assert s["rss_mb_at_60s"] > 0 and s["rss_growth_after_60s_mb"] is not None
    assert s["max_rss_growth_after_60s_mb"] >= 0
