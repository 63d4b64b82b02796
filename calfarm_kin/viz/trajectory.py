"""Trajectory and configuration files: save, load and check."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calfarm_kin.errors import CalfarmError, CalfarmFileNotFoundError
from calfarm_kin.model.robot import Robot

__all__ = [
    "TRAJECTORY_FORMAT",
    "Trajectory",
    "save_trajectory",
    "load_trajectory",
    "load_configuration",
]


TRAJECTORY_FORMAT = "calfarm-trajectory"


@dataclass
class Trajectory:
    """Time-stamped configurations: times_s (T,) strictly increasing, q (T, nq) Pinocchio order."""

    times_s: np.ndarray
    q: np.ndarray

    def __post_init__(self) -> None:
        self.times_s = np.asarray(self.times_s, dtype=float).reshape(-1)
        self.q = np.atleast_2d(np.asarray(self.q, dtype=float))
        if self.q.shape[0] != self.times_s.shape[0]:
            raise CalfarmError(
                f"trajectory needs one q per time stamp: {self.times_s.shape[0]} "
                f"times, {self.q.shape[0]} configurations"
            )
        if self.times_s.size == 0:
            raise CalfarmError("trajectory is empty (no time stamps)")
        if not (np.all(np.isfinite(self.times_s)) and np.all(np.isfinite(self.q))):
            raise CalfarmError("trajectory times and q must be finite (found NaN or inf)")
        if np.any(np.diff(self.times_s) <= 0):
            raise CalfarmError("trajectory times must be strictly increasing")

    @property
    def duration_s(self) -> float:
        return float(self.times_s[-1] - self.times_s[0])

    def check(self, robot: Robot) -> "Trajectory":
        if self.q.shape[1] != robot.model.nq:
            raise CalfarmError(
                f"trajectory q has {self.q.shape[1]} columns, the robot has "
                f"nq = {robot.model.nq} (Pinocchio order)"
            )
        return self


def save_trajectory(path: str | Path, times_s, q, joint_names: list[str] | None = None) -> Path:
    """Write a trajectory log: `.json` ({"format", "version", "t_s", "q"}) or `.npz` (t_s, q)."""
    traj = Trajectory(times_s, q)
    path = Path(path)
    if path.suffix == ".json":
        doc = {
            "format": TRAJECTORY_FORMAT,
            "version": 1,
            "q_order": "pinocchio",
            "t_s": traj.times_s.tolist(),
            "q": traj.q.tolist(),
        }
        if joint_names is not None:
            doc["joint_names"] = list(joint_names)
        path.write_text(json.dumps(doc))
    elif path.suffix == ".npz":
        np.savez(path, t_s=traj.times_s, q=traj.q)
    else:
        raise CalfarmError(f"trajectory log must end in .json or .npz, got {path.name!r}")
    return path


def load_trajectory(path: str | Path, robot: Robot | None = None) -> Trajectory:
    """Read a `.json` or `.npz` trajectory log (see `save_trajectory`); checks nq if given a robot."""
    path = Path(path)
    if not path.is_file():
        raise CalfarmFileNotFoundError(f"trajectory log not found: {path}")
    if path.suffix == ".npz":
        with np.load(path) as data:
            missing = {"t_s", "q"} - set(data.files)
            if missing:
                raise CalfarmError(
                    f"{path.name} lacks array(s) {sorted(missing)}; a trajectory "
                    f".npz holds t_s (T,) and q (T, nq)"
                )
            traj = Trajectory(data["t_s"], data["q"])
    elif path.suffix == ".json":
        try:
            doc = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise CalfarmError(f"{path.name} is not valid JSON: {exc}") from None
        if not isinstance(doc, dict) or "t_s" not in doc or "q" not in doc:
            raise CalfarmError(f"{path.name} must be a JSON object with keys 't_s' and 'q'")
        if doc.get("format", TRAJECTORY_FORMAT) != TRAJECTORY_FORMAT:
            raise CalfarmError(
                f"{path.name} has format {doc['format']!r}, expected {TRAJECTORY_FORMAT!r}"
            )
        traj = Trajectory(doc["t_s"], doc["q"])
    else:
        raise CalfarmError(f"trajectory log must end in .json or .npz, got {path.name!r}")
    return traj.check(robot) if robot is not None else traj


def load_configuration(path: str | Path, robot: Robot) -> np.ndarray:
    """q from a file: `.npy`, `.json` (a list, or {"q": [...]}) or whitespace-separated text."""
    path = Path(path)
    if not path.is_file():
        raise CalfarmFileNotFoundError(f"configuration file not found: {path}")
    if path.suffix == ".npy":
        q = np.load(path)
    elif path.suffix == ".json":
        try:
            doc = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise CalfarmError(f"{path.name} is not valid JSON: {exc}") from None
        q = doc["q"] if isinstance(doc, dict) and "q" in doc else doc
    else:
        try:
            q = np.loadtxt(path, dtype=float).reshape(-1)
        except ValueError as exc:
            raise CalfarmError(f"{path.name} is not whitespace-separated numbers: {exc}") from None
    try:
        q = np.asarray(q, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise CalfarmError(f"{path.name} does not hold a list of numbers") from None
    return robot.check_q(q)
