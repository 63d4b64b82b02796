"""Reachable workspace of the pinch points with the legs standing: samples, metrics, figures.

Answers the paper's Fig. 3 questions from the model itself: how low and how high each gripper
reaches, where the arm bases sit, how far the left and right sets overlap across the centreline,
and how far a trunk-mounted arm would have to reach for the same floor-level point. The pinch
points come from `kinematics.ArmChain.fk` (read out of the Pinocchio model); collision filtering
uses `collision.CollisionChecker` (Pinocchio + coal).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from .design import SIDES
from .kinematics import ArmChain, arm_chain
from .model import Robot, check_side, geometry_vertices

__all__ = [
    "SCHEMA", "VOXEL_SIZE_M", "TRUNK_MOUNT_HEIGHT_M", "METHODS",
    "SideMetrics", "OverlapMetrics", "TrunkMountComparison", "SetMetrics", "SideSample",
    "WorkspaceReport", "pinch_points", "sample_arm_q", "sample", "side_metrics", "voxel_overlap",
    "trunk_mount_comparison", "set_metrics", "analyse", "distal_floor_contact",
    "geometry_vertices", "stance_outline", "plot_views", "write_report", "format_headline",
]

SCHEMA = "calfarm.workspace/1"
VOXEL_SIZE_M = 0.01
# paper Sec. III "Workspace": a trunk mount sits 0.36 m above the floor (vs 0.18 m on the calf)
TRUNK_MOUNT_HEIGHT_M = 0.36
METHODS = ("random", "grid")
# below this floor depth a vertex of a convex part is certainly in contact with z = 0 for coal too
_FLOOR_TOL_M = 1e-6


# --------------------------------------------------------------------------- samples and FK

def pinch_points(robot: Robot, side: str, arm_q, q=None) -> np.ndarray:
    """(N, 3) world pinch points [m] of `side` for arm joints (N, 3) in (q1, q2, q3) order,
    legs and base held at q (default: the standing stance)."""
    return arm_chain(robot, check_side(side), q).fk(arm_q)


def _check_n(n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n <= 0:
        raise ValueError(f"number of samples must be a positive integer, got {n!r}")
    return int(n)


def sample_arm_q(lower, upper, n: int, method: str = "random", seed: int = 0) -> np.ndarray:
    """Arm joint samples within [lower, upper] (3 joints each).

    "random": n uniform samples from a seeded generator. "grid": the regular k x k x k grid with
    the smallest k such that k^3 >= n, limits included (so it can return more than n samples).
    """
    n = _check_n(n)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if method == "random":
        return np.random.default_rng(seed).uniform(lower, upper, (n, 3))
    if method == "grid":
        k = int(np.ceil(round(n ** (1.0 / 3.0), 9)))
        while k ** 3 < n:
            k += 1
        axes = [np.linspace(lo, hi, k) if k > 1 else np.array([(lo + hi) / 2])
                for lo, hi in zip(lower, upper)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    raise ValueError(f"sampling method must be one of {list(METHODS)}, got {method!r}")


# --------------------------------------------------------------------------- geometry helpers

def _distal_local_points(robot: Robot, side: str, q: np.ndarray) -> np.ndarray:
    """Surface points of the collision parts carried by the yaw joint (gripper, fingers at the
    gripper opening in q), expressed in the yaw joint's child frame [m]."""
    m = robot.model
    yaw = robot.joint_id(robot.arm_joint_names(side)[2])
    carried = set(m.subtrees[yaw])
    pin.forwardKinematics(m, robot.data, q)
    yaw_inv = robot.data.oMi[yaw].inverse()
    pts = []
    for go in robot.collision_model.geometryObjects:
        if go.parentJoint in carried:
            rel = yaw_inv * robot.data.oMi[go.parentJoint] * go.placement
            pts.append(geometry_vertices(go) @ rel.rotation.T + rel.translation)
    return np.vstack(pts)


def distal_floor_contact(chain: ArmChain, local_points: np.ndarray, arm_q) -> np.ndarray:
    """(N,) True where a surface point of the gripper or fingers is below the floor z = 0.

    Vectorised over the samples; a True here is a certain floor collision (the points lie on the
    convex parts), a False still needs the full collision check.
    """
    return chain.lowest_z(arm_q, local_points) < -_FLOOR_TOL_M


# --------------------------------------------------------------------------- metrics

@dataclass
class SideMetrics:
    """Workspace numbers of one arm over one set of samples (heights are world z, floor = 0)."""

    side: str
    n_samples: int
    pinch_height_min_m: float | None
    pinch_height_max_m: float | None
    arm_base_height_m: float
    arm_base_m: list[float]
    x_min_m: float | None
    x_max_m: float | None
    y_min_m: float | None
    y_max_m: float | None
    z_min_m: float | None
    z_max_m: float | None
    convex_hull_volume_m3: float | None
    lowest_point_m: list[float] | None
    lowest_point_arm_q: list[float] | None   # (q1 [m], q2 [rad], q3 [rad]) of the lowest point
    highest_point_arm_q: list[float] | None


def _hull_volume_m3(points: np.ndarray, chunk: int = 1 << 18) -> float | None:
    """Convex-hull volume [m^3], built chunk by chunk (the hull of a union is the hull of the
    previous hull's vertices and the next chunk), so memory stays bounded for large N."""
    from scipy.spatial import ConvexHull, QhullError

    if points.shape[0] < 4:
        return None
    try:
        keep = points[:0]
        for s in range(0, points.shape[0], chunk):
            cand = np.vstack([keep, points[s:s + chunk]])
            if cand.shape[0] >= 4:
                keep = cand[ConvexHull(cand).vertices]
            else:
                keep = cand
        return float(ConvexHull(keep).volume)
    except QhullError:  # all points coplanar
        return None


def side_metrics(side: str, arm_q: np.ndarray, points: np.ndarray,
                 arm_base_m: np.ndarray) -> SideMetrics:
    """Heights, extents, hull volume and extreme samples of one arm's pinch points."""
    base = [float(v) for v in arm_base_m]
    if points.shape[0] == 0:
        return SideMetrics(side, 0, None, None, base[2], base, None, None, None, None, None, None,
                           None, None, None, None)
    lo, hi = points.min(axis=0), points.max(axis=0)
    k_lo, k_hi = int(np.argmin(points[:, 2])), int(np.argmax(points[:, 2]))
    return SideMetrics(
        side=side, n_samples=int(points.shape[0]),
        pinch_height_min_m=float(lo[2]), pinch_height_max_m=float(hi[2]),
        arm_base_height_m=base[2], arm_base_m=base,
        x_min_m=float(lo[0]), x_max_m=float(hi[0]), y_min_m=float(lo[1]), y_max_m=float(hi[1]),
        z_min_m=float(lo[2]), z_max_m=float(hi[2]),
        convex_hull_volume_m3=_hull_volume_m3(points),
        lowest_point_m=points[k_lo].tolist(), lowest_point_arm_q=arm_q[k_lo].tolist(),
        highest_point_arm_q=arm_q[k_hi].tolist())


@dataclass
class OverlapMetrics:
    """Voxels (cubes of voxel_size_m on a grid with y = 0 as a face) occupied by both arms."""

    voxel_size_m: float
    left_voxels: int
    right_voxels: int
    overlap_voxels: int
    overlap_volume_m3: float
    overlap_y_min_m: float | None     # outer faces of the overlapping voxels
    overlap_y_max_m: float | None
    overlap_z_min_m: float | None
    overlap_z_max_m: float | None
    crosses_centreline: bool          # overlapping voxels on both sides of y = 0


_KEY_BITS = 21                        # per axis: +-2^20 voxels (+-10 km at 1 cm)
_KEY_OFFSET = 1 << (_KEY_BITS - 1)


def _voxel_keys(points: np.ndarray, voxel: float, chunk: int = 1 << 20) -> np.ndarray:
    """Sorted unique int64 codes of the voxels holding the points (3 x 21-bit indices)."""
    keys = []
    for s in range(0, points.shape[0], chunk):
        idx = np.floor(points[s:s + chunk] / voxel).astype(np.int64) + _KEY_OFFSET
        if idx.size and (idx.min() < 0 or idx.max() >= 1 << _KEY_BITS):
            raise ValueError(f"points too far from the origin for {voxel} m voxels")
        keys.append(np.unique((idx[:, 0] << (2 * _KEY_BITS)) | (idx[:, 1] << _KEY_BITS)
                              | idx[:, 2]))
    return np.unique(np.concatenate(keys)) if keys else np.empty(0, dtype=np.int64)


def _decode(keys: np.ndarray) -> np.ndarray:
    mask = (1 << _KEY_BITS) - 1
    return np.stack([(keys >> (2 * _KEY_BITS)) & mask, (keys >> _KEY_BITS) & mask,
                     keys & mask], axis=1) - _KEY_OFFSET


def voxel_overlap(left: np.ndarray, right: np.ndarray,
                  voxel_size_m: float = VOXEL_SIZE_M) -> OverlapMetrics:
    """Intersection of the two arms' occupied voxels at the given size."""
    if not np.isfinite(voxel_size_m) or voxel_size_m <= 0:
        raise ValueError(f"voxel size must be a positive length in metres, got {voxel_size_m!r}")
    kl, kr = _voxel_keys(left, voxel_size_m), _voxel_keys(right, voxel_size_m)
    both = _decode(np.intersect1d(kl, kr, assume_unique=True))
    n = len(both)
    if n == 0:
        return OverlapMetrics(voxel_size_m, len(kl), len(kr), 0, 0.0, None, None, None, None,
                              False)
    return OverlapMetrics(
        voxel_size_m=voxel_size_m, left_voxels=len(kl), right_voxels=len(kr), overlap_voxels=n,
        overlap_volume_m3=n * voxel_size_m ** 3,
        overlap_y_min_m=float(both[:, 1].min() * voxel_size_m),
        overlap_y_max_m=float((both[:, 1].max() + 1) * voxel_size_m),
        overlap_z_min_m=float(both[:, 2].min() * voxel_size_m),
        overlap_z_max_m=float((both[:, 2].max() + 1) * voxel_size_m),
        crosses_centreline=bool((both[:, 1] < 0).any() and (both[:, 1] >= 0).any()))


@dataclass
class TrunkMountComparison:
    """Reach to the arm's lowest sampled pinch point from our calf mount vs from a trunk mount.

    reach_ratio: trunk mount directly above the floor point (the paper's comparison) over our
    3-D reach; same_offset: trunk mount at our arm base's x, y but trunk height; vertical: drops.
    """

    side: str
    floor_point_m: list[float]
    calf_base_height_m: float
    trunk_base_height_m: float
    calf_reach_m: float
    trunk_reach_m: float
    reach_ratio: float
    trunk_reach_same_offset_m: float
    reach_ratio_same_offset: float
    calf_vertical_drop_m: float
    trunk_vertical_drop_m: float
    vertical_drop_ratio: float
    base_height_ratio: float


def trunk_mount_comparison(side: str, points: np.ndarray, arm_base_m: np.ndarray,
                           trunk_height_m: float = TRUNK_MOUNT_HEIGHT_M
                           ) -> TrunkMountComparison | None:
    """Compare reaches for the lowest of `points`; None for an empty set."""
    if points.shape[0] == 0:
        return None
    p = points[int(np.argmin(points[:, 2]))]
    base = np.asarray(arm_base_m, dtype=float)
    calf = float(np.linalg.norm(p - base))
    trunk_above = float(trunk_height_m - p[2])
    trunk_same = float(np.linalg.norm(p - np.array([base[0], base[1], trunk_height_m])))
    drop_calf = float(base[2] - p[2])
    return TrunkMountComparison(
        side=side, floor_point_m=p.tolist(), calf_base_height_m=float(base[2]),
        trunk_base_height_m=float(trunk_height_m), calf_reach_m=calf,
        trunk_reach_m=trunk_above, reach_ratio=trunk_above / calf,
        trunk_reach_same_offset_m=trunk_same, reach_ratio_same_offset=trunk_same / calf,
        calf_vertical_drop_m=drop_calf, trunk_vertical_drop_m=trunk_above,
        vertical_drop_ratio=trunk_above / drop_calf,
        base_height_ratio=float(trunk_height_m / base[2]))


@dataclass
class SetMetrics:
    """All metrics of one set of samples (raw or collision-free) for both arms."""

    left: SideMetrics
    right: SideMetrics
    overlap: OverlapMetrics
    trunk_mount: dict[str, TrunkMountComparison | None]


def set_metrics(samples: dict[str, "SideSample"], which: str,
                voxel_size_m: float = VOXEL_SIZE_M) -> SetMetrics:
    """Metrics of the 'raw' or 'collision_free' points of a left and a right sample."""
    pts = {s: samples[s].points_of(which) for s in SIDES}
    return SetMetrics(
        left=samples["left"].metrics_of(which), right=samples["right"].metrics_of(which),
        overlap=voxel_overlap(pts["left"], pts["right"], voxel_size_m),
        trunk_mount={s: trunk_mount_comparison(s, pts[s], samples[s].arm_base_m) for s in SIDES})


# --------------------------------------------------------------------------- sampling one side

@dataclass
class SideSample:
    """Joint samples of one arm, their pinch points and metrics (raw and, if asked, filtered)."""

    side: str
    method: str
    seed: int
    arm_q: np.ndarray                         # (N, 3) (q1 [m], q2 [rad], q3 [rad])
    points: np.ndarray                        # (N, 3) world pinch points [m]
    arm_base_m: np.ndarray                    # (3,)
    collision_free: np.ndarray | None         # (N,) bool, None when not checked
    raw: SideMetrics
    filtered: SideMetrics | None              # metrics of the collision-free subset
    timings_s: dict[str, float] = field(default_factory=dict)

    def points_of(self, which: str) -> np.ndarray:
        if which == "raw":
            return self.points
        if which == "collision_free":
            if self.collision_free is None:
                raise ValueError("this sample was taken without collision_free=True")
            return self.points[self.collision_free]
        raise ValueError(f"set must be 'raw' or 'collision_free', got {which!r}")

    def metrics_of(self, which: str) -> SideMetrics:
        self.points_of(which)
        return self.raw if which == "raw" else self.filtered


def _collision_free_mask(robot: Robot, side: str, q: np.ndarray, chain: ArmChain,
                         arm_q: np.ndarray, points: np.ndarray, progress: bool) -> np.ndarray:
    """Samples whose pinch point is above the floor and whose arm parts touch neither the robot
    (own calf included) nor the floor (coal); certain floor contacts are found vectorised and
    skip coal."""
    from .collision import CollisionChecker

    free = points[:, 2] >= 0.0
    free &= ~distal_floor_contact(chain, _distal_local_points(robot, side, q), arm_q)
    checker = CollisionChecker(robot, sides=(side,))
    todo = np.flatnonzero(free)
    qq = q.copy()
    idx = robot.arm_q_indices(side)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc=f"collisions {side}", unit="sample", leave=False)
    for k, i in enumerate(todo):
        qq[idx] = arm_q[i]
        if checker.in_collision(qq):
            free[i] = False
        if bar is not None and k % 1000 == 999:
            bar.update(1000)
    if bar is not None:
        bar.update(len(todo) - bar.n)
        bar.close()
    return free


def sample(robot: Robot, side: str, n: int, method: str = "random", seed: int = 0, q=None,
           collision_free: bool = False, progress: bool = False) -> SideSample:
    """Sample one arm's joints over their limits, legs/base at q (default: standing stance).

    Returns the joint samples, pinch points and metrics; with collision_free=True also the mask
    of samples clear of the robot and floor and the metrics of that subset.
    """
    check_side(side)
    _check_n(n)
    q = robot.standing_configuration() if q is None else robot.check_q(q)
    t0 = time.perf_counter()
    chain = arm_chain(robot, side, q)
    arm_q = sample_arm_q(chain.lower, chain.upper, n, method, seed)
    t1 = time.perf_counter()
    points = chain.fk(arm_q)
    t2 = time.perf_counter()
    base = robot.arm_base_point(q, side)
    timings = {"sample_s": t1 - t0, "fk_s": t2 - t1}
    mask = None
    filtered = None
    if collision_free:
        mask = _collision_free_mask(robot, side, q, chain, arm_q, points, progress)
        timings["collision_s"] = time.perf_counter() - t2
        filtered = side_metrics(side, arm_q[mask], points[mask], base)
    t3 = time.perf_counter()
    raw = side_metrics(side, arm_q, points, base)
    timings["metrics_s"] = time.perf_counter() - t3
    return SideSample(side, method, int(seed), arm_q, points, base, mask, raw, filtered, timings)


# --------------------------------------------------------------------------- both sides

@dataclass
class WorkspaceReport:
    """Samples of both arms and the metrics of the raw and collision-free sets."""

    samples: dict[str, SideSample]
    raw: SetMetrics
    collision_free: SetMetrics | None
    q: np.ndarray
    method: str
    seed: int
    n_requested: int
    voxel_size_m: float

    def to_dict(self) -> dict:
        return {
            "schema": SCHEMA,
            "method": self.method,
            "seed": self.seed,
            "samples_requested_per_side": self.n_requested,
            "samples_per_side": {s: int(self.samples[s].points.shape[0]) for s in SIDES},
            "voxel_size_m": self.voxel_size_m,
            "trunk_mount_height_m": TRUNK_MOUNT_HEIGHT_M,
            "floor_z_m": 0.0,
            "base_configuration_q": [float(v) for v in self.q],
            "timings_s": {s: self.samples[s].timings_s for s in SIDES},
            "raw": asdict(self.raw),
            "collision_free": None if self.collision_free is None else asdict(self.collision_free),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)


def analyse(robot: Robot, n: int, method: str = "random", seed: int = 0, q=None,
            collision_free: bool = False, voxel_size_m: float = VOXEL_SIZE_M,
            progress: bool = False) -> WorkspaceReport:
    """Sample both arms (the right with seed + 1) and compute every metric."""
    _check_n(n)
    if not np.isfinite(voxel_size_m) or voxel_size_m <= 0:
        raise ValueError(f"voxel size must be a positive length in metres, got {voxel_size_m!r}")
    q = robot.standing_configuration() if q is None else robot.check_q(q)
    samples = {s: sample(robot, s, n, method, seed + k, q, collision_free, progress)
               for k, s in enumerate(SIDES)}
    raw = set_metrics(samples, "raw", voxel_size_m)
    free = set_metrics(samples, "collision_free", voxel_size_m) if collision_free else None
    return WorkspaceReport(samples, raw, free, q, method, int(seed), int(n), float(voxel_size_m))


# --------------------------------------------------------------------------- figures

def stance_outline(robot: Robot, q, plane: str) -> list[np.ndarray]:
    """2-D convex outlines (each (K, 2)) of every collision geometry of the robot at q,
    projected onto the 'xz' or 'yz' plane [m]."""
    from scipy.spatial import ConvexHull, QhullError

    cols = {"xz": (0, 2), "yz": (1, 2)}.get(plane)
    if cols is None:
        raise ValueError(f"plane must be 'xz' or 'yz', got {plane!r}")
    q = robot.check_q(q)
    pin.forwardKinematics(robot.model, robot.data, q)
    out = []
    for go in robot.collision_model.geometryObjects:
        oMg = robot.data.oMi[go.parentJoint] * go.placement
        pts = (geometry_vertices(go) @ oMg.rotation.T + oMg.translation)[:, cols]
        try:
            hull = ConvexHull(pts)
        except QhullError:
            continue
        out.append(pts[hull.vertices])
    return out


_COLOURS = {"left": "tab:blue", "right": "tab:red"}


def plot_views(report: WorkspaceReport, robot: Robot, out_dir, which: str | None = None,
               max_points: int = 100_000) -> dict[str, Path]:
    """Write workspace_side.png (x-z) and workspace_front.png (y-z); returns their paths.

    Draws the `which` set (default: collision-free if computed, else raw), at most max_points
    per arm (a seeded random subset), over the stance outline, with the floor and arm bases.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Polygon

    if which is None:
        which = "collision_free" if report.collision_free is not None else "raw"
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    metrics = report.raw if which == "raw" else report.collision_free
    rng = np.random.default_rng(0)
    paths = {}
    for view, plane, (c0, label0) in (("side", "xz", (0, "x (forward) [m]")),
                                      ("front", "yz", (1, "y (left) [m]"))):
        fig, ax = plt.subplots(figsize=(7, 5), dpi=130)
        for poly in stance_outline(robot, report.q, plane):
            ax.add_patch(Polygon(poly, closed=True, facecolor="0.85", edgecolor="0.4",
                                 linewidth=0.5, alpha=0.7, zorder=1))
        for s in SIDES:
            pts = report.samples[s].points_of(which)
            if pts.shape[0] > max_points:
                pts = pts[rng.choice(pts.shape[0], max_points, replace=False)]
            alpha = float(np.clip(8000 / max(pts.shape[0], 1), 0.06, 0.6))   # dense but not solid
            ax.scatter(pts[:, c0], pts[:, 2], s=0.4, c=_COLOURS[s], alpha=alpha, linewidths=0,
                       rasterized=True, zorder=2)
            base = report.samples[s].arm_base_m
            ax.plot(base[c0], base[2], marker="x", color="k", ms=7, zorder=4)
        ax.axhline(0.0, color="k", lw=1.2, zorder=3)
        ax.axhspan(-0.05, 0.0, color="0.6", alpha=0.4, zorder=0)
        if view == "front":
            ax.axvline(0.0, color="k", lw=0.6, ls="--", zorder=3)
        lm, rm = metrics.left, metrics.right
        zs = [v for v in (lm.pinch_height_min_m, rm.pinch_height_min_m,
                          lm.pinch_height_max_m, rm.pinch_height_max_m) if v is not None]
        span = f"pinch points {min(zs):.3f}-{max(zs):.3f} m above the floor" if zs else "no points"
        handles = [Line2D([], [], ls="", marker="o", color=_COLOURS["left"], label="left arm"),
                   Line2D([], [], ls="", marker="o", color=_COLOURS["right"], label="right arm"),
                   Line2D([], [], ls="", marker="x", color="k",
                          label=f"arm base ({lm.arm_base_height_m:.3f} m)"),
                   Line2D([], [], color="k", label="floor")]
        ax.legend(handles=handles, loc="upper right", fontsize=8)
        title = "(a) side view" if view == "side" else "(b) front view"
        ax.set_title(f"{title}: {span} "
                     f"({which.replace('_', '-')}, {lm.n_samples + rm.n_samples:,} samples)",
                     fontsize=9)
        ax.set_xlabel(label0)
        ax.set_ylabel("z (up) [m]")
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_ylim(bottom=-0.03)
        fig.tight_layout()
        path = out_dir / f"workspace_{view}.png"
        fig.savefig(path)
        plt.close(fig)
        paths[view] = path
    return paths


def write_report(report: WorkspaceReport, robot: Robot, out_dir) -> dict[str, Path]:
    """workspace.json plus both figures in out_dir; returns the paths by name."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = plot_views(report, robot, out_dir)
    paths["json"] = out_dir / "workspace.json"
    paths["json"].write_text(report.to_json() + "\n")
    return paths


def _litres(sm: SideMetrics) -> str:
    v = sm.convex_hull_volume_m3
    return "n/a" if v is None else f"{v * 1e3:.2f} L"


def format_headline(report: WorkspaceReport) -> str:
    """The numbers the paper quotes, per set and side, as a few lines of text."""
    lines = []
    sets = [("raw", report.raw)]
    if report.collision_free is not None:
        sets.append(("collision-free", report.collision_free))
    for name, m in sets:
        lines.append(f"{name}:")
        for sm in (m.left, m.right):
            if sm.n_samples == 0:
                lines.append(f"  {sm.side:5s} no samples")
                continue
            lines.append(
                f"  {sm.side:5s} n={sm.n_samples:,}  pinch z {sm.pinch_height_min_m:.4f}.."
                f"{sm.pinch_height_max_m:.4f} m  arm base z {sm.arm_base_height_m:.4f} m  "
                f"y {sm.y_min_m:+.3f}..{sm.y_max_m:+.3f} m  hull {_litres(sm)}")
        o = m.overlap
        span = (f"y {o.overlap_y_min_m:+.2f}..{o.overlap_y_max_m:+.2f} m"
                if o.overlap_voxels else "empty")
        lines.append(f"  overlap {o.overlap_volume_m3 * 1e6:.0f} cm^3 ({o.overlap_voxels} voxels "
                     f"of {o.voxel_size_m * 100:g} cm), {span}, "
                     f"crosses y = 0: {o.crosses_centreline}")
        t = m.trunk_mount["left"]
        if t is not None:
            lines.append(
                f"  trunk mount: base {t.calf_base_height_m:.3f} m vs {t.trunk_base_height_m} m; "
                f"reach to the floor point {t.calf_reach_m:.3f} m vs {t.trunk_reach_m:.3f} m "
                f"(x{t.reach_ratio:.2f}; same offset x{t.reach_ratio_same_offset:.2f}; "
                f"vertical drop x{t.vertical_drop_ratio:.2f})")
    return "\n".join(lines)
