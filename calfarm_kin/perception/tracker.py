"""Marker tracking over frames: a constant-position Kalman filter per marker whose gate follows
the measured noise, and the paper's fallback of recent full detections for partial ones."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from calfarm_kin.errors import CalfarmError
from calfarm_kin.perception.camera import PinholeCamera
from calfarm_kin.perception.markers import (
    MarkerDetection,
    detect_marker,
    detect_markers,
)
from calfarm_kin.quantities import quantity

__all__ = ["TrackerOptions", "MarkerTracker"]


@dataclass(frozen=True)
class TrackerOptions:
    """The numbers of one marker's tracker (and of pairing detections with trackers)."""

    history_frames: int = quantity(
        5, "frames", "design: full detections kept for the recent mean and partial frames"
    )
    min_pixels: int = quantity(3, "px", "design: red pixels a marker region needs")
    gate_min_m: float = quantity(
        0.05, "m", "design: the gate never narrows below this (the former fixed gate)"
    )
    gate_max_m: float = quantity(
        0.15, "m", "design: nor widens beyond this, however noisy or long unseen"
    )
    gate_sigmas: float = quantity(
        4.0, "1", "design: gate radius in standard deviations of the predicted detection"
    )
    motion_std_m: float = quantity(
        0.005, "m", "design: how far a marker may move per frame (the filter's process noise)"
    )
    noise_init_std_m: float = quantity(
        0.02, "m", "design: detection noise assumed until it is measured"
    )
    noise_min_std_m: float = quantity(
        0.002, "m", "design: floor of the measured detection noise (pixel quantisation)"
    )
    noise_window_frames: int = quantity(
        15, "frames", "design: innovations the detection noise is measured over"
    )
    merged_m: float = quantity(
        0.02, "m", "design: two trackers this close follow one merged region"
    )
    split_gate_scale: float = quantity(
        2.0, "1", "design: gate factor while a merged region splits in two"
    )

    def __post_init__(self) -> None:
        if self.history_frames < 1 or self.noise_window_frames < 2:
            raise CalfarmError(
                f"history_frames must be >= 1 and noise_window_frames >= 2, got "
                f"{self.history_frames} and {self.noise_window_frames}"
            )
        if not 0.0 < self.gate_min_m <= self.gate_max_m:
            raise CalfarmError(
                f"need 0 < gate_min_m <= gate_max_m, got {self.gate_min_m}, {self.gate_max_m}"
            )


class MarkerTracker:
    """Per-frame detection of one marker, filtered, with the paper's partial-detection fallback.

    Full detections update a constant-position Kalman filter (`estimate`) and are kept in a
    window (`recent`); a partial detection is replaced by the window's average (or dropped,
    returning None, if there is none yet). The measurement noise is estimated online from the
    filter's innovations, so the gate (`gate_m`) widens with the noise and while the marker is
    unseen, within [gate_min_m, gate_max_m]. With several markers in view,
    `update(..., near=p)` follows the detection closest to the world point p, within the gate.
    `frames_since_seen` counts consecutive frames without a usable estimate (vision loss).
    """

    def __init__(self, options: TrackerOptions | None = None):
        self.options = TrackerOptions() if options is None else options
        self.recent: deque[np.ndarray] = deque(maxlen=self.options.history_frames)
        self.min_pixels = self.options.min_pixels
        self.frames_since_seen = 0
        self.last: MarkerDetection | None = None
        self._x: np.ndarray | None = None  # filtered p_g [m, world]
        self._p = np.zeros((3, 3))  # its covariance [m^2]
        # (innovation, its prior covariance) of the last updates: the noise measurement
        self._innov: deque[tuple[np.ndarray, np.ndarray]] = deque(
            maxlen=self.options.noise_window_frames
        )

    def reset(self) -> None:
        self.recent.clear()
        self._innov.clear()
        self.frames_since_seen = 0
        self.last = None
        self._x = None

    @property
    def estimate(self) -> np.ndarray | None:
        """The filtered p_g [m, world], None before the first full detection."""
        return None if self._x is None else self._x.copy()

    @property
    def noise_cov_m2(self) -> np.ndarray:
        """The detection noise covariance [m^2] measured from the recent innovations
        (their second moment less the filter's own share), within the options' bounds."""
        o = self.options
        if len(self._innov) < 2:
            return np.eye(3) * o.noise_init_std_m**2
        nu = np.array([n for n, _ in self._innov])
        raw = nu.T @ nu / len(nu) - np.mean([p for _, p in self._innov], axis=0)
        w, v = np.linalg.eigh(0.5 * (raw + raw.T))
        hi = (o.gate_max_m / o.gate_sigmas) ** 2
        cov: np.ndarray = (v * np.clip(w, o.noise_min_std_m**2, hi)) @ v.T
        return cov

    @property
    def gate_m(self) -> float:
        """Radius [m] around the prediction within which the next detection is accepted."""
        o = self.options
        p = self._p if self._x is not None else np.zeros((3, 3))
        s = p + np.eye(3) * o.motion_std_m**2 + self.noise_cov_m2
        radius = o.gate_sigmas * float(np.sqrt(np.linalg.eigvalsh(s)[-1]))
        return float(np.clip(radius, o.gate_min_m, o.gate_max_m))

    def _select(
        self, dets: list[MarkerDetection], near: ArrayLike | None, gate_m: float
    ) -> MarkerDetection | None:
        if not dets:
            return None
        if near is None:
            return dets[0]
        near = np.asarray(near, float)
        dist = [np.linalg.norm(d.p_world - near) for d in dets]
        k = int(np.argmin(dist))
        return dets[k] if dist[k] <= gate_m else None

    def _filter(self, z: np.ndarray, gate_m: float) -> None:
        """One Kalman update with detection z; a detection outside the gate restarts the filter
        there (a marker re-acquired, or a tracker handed another marker while searching)."""
        if self._x is None or np.linalg.norm(z - self._x) > gate_m:
            self._x, self._p = z.copy(), self.noise_cov_m2
            self._innov.clear()
            return
        r = self.noise_cov_m2
        nu, p_prior = z - self._x, self._p.copy()
        gain = p_prior @ np.linalg.inv(p_prior + r)
        self._x = self._x + gain @ nu
        self._p = (np.eye(3) - gain) @ p_prior
        self._innov.append((nu, p_prior))

    def update(
        self,
        rgb: np.ndarray,
        depth_m: np.ndarray,
        camera: PinholeCamera,
        near: ArrayLike | None = None,
        detections: list[MarkerDetection] | None = None,
    ) -> MarkerDetection | None:
        """This frame's detection (None when the marker is not usable in this frame); the
        filtered estimate is `estimate` afterwards.

        `detections`: this frame's `detect_markers(rgb, depth_m, camera, self.min_pixels)` when
        the caller has it already (several trackers on one frame share one detection pass).
        """
        gate = self.gate_m
        if self._x is not None:  # one frame passes: the marker may have moved
            self._p = self._p + np.eye(3) * self.options.motion_std_m**2
        if near is None:
            det = detect_marker(rgb, depth_m, camera, self.min_pixels)
        else:
            if detections is None:
                detections = detect_markers(rgb, depth_m, camera, self.min_pixels)
            det = self._select(detections, near, gate)
        if det is not None and det.partial:
            if self.recent:
                det = MarkerDetection(
                    np.mean(self.recent, axis=0),
                    det.pixel_a,
                    det.pixel_b,
                    det.n_pixels,
                    True,
                    from_history=True,
                )
            else:
                det = None
        elif det is not None:
            self.recent.append(det.p_world)
            self._filter(det.p_world, gate)
        self.frames_since_seen = 0 if det is not None else self.frames_since_seen + 1
        if det is not None:
            self.last = det
        return det
