"""Terrain scenes in front of the robot: slopes, steps, stairs and rough ground.

`parse_terrain("slope:15")` checks a spec (`flat`, `slope:DEG`, `step:M`, `stairs:M`, `rough:M`,
`patches:M`; a negative slope, step or stairs goes down) and `Terrain.add_to(spec)` adds its
geoms to a MuJoCo spec: boxes for slopes, steps and stairs, a heightfield for rough ground. The
robot starts at the origin facing +x; a slope, step or stairs begins `START_CLEAR_M` plus a
seeded 0-30 cm ahead of it (so that seeds meet its edge at every phase of the gait) and runs on
along +x. `height_m(x, y)` is the ground's height there (the judges and the start pose read it;
the walker does not: it walks blind).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from calfarm_kin.errors import CalfarmError

__all__ = ["TERRAIN_FORMS", "Terrain", "parse_terrain", "START_CLEAR_M"]

TERRAIN_FORMS = (
    "flat",
    "slope:DEG",
    "step:M",
    "stairs:M",
    "rough:M",
    "patches:M",
)
START_CLEAR_M = 1.0  # flat ground between the start and the feature (at least)
START_JITTER_M = 0.3  # ... plus up to this, drawn from the seed (slope, step, stairs)
SLOPE_RUN_M = 3.0  # horizontal length of a slope
FEATURE_LEN_M = 12.0  # the plateau after a slope, step or stairs; the rough strip's length
HALF_WIDTH_M = 2.0
STAIR_TREAD_M = 0.30
STAIR_COUNT = 6
HFIELD_CELL_M = 0.05
ROUGH_GRID_M = 0.2  # random heights on this grid, interpolated to the cells
ROUGH_TAPER_M = 0.3  # the strip's edges blend from the floor to the rough level
PATCH_M = 3.0  # patches: a checkerboard of rough and flat tiles this wide
PATCH_FIELD_M = 40.0
_LIMITS = {"slope": 30.0, "step": 0.2, "stairs": 0.2, "rough": 0.05, "patches": 0.05}
_UNITS = {"slope": "deg", "step": "m", "stairs": "m", "rough": "m", "patches": "m"}


def _bad(spec: str, why: str) -> CalfarmError:
    return CalfarmError(
        f"terrain {spec!r}: {why}; allowed: {' | '.join(TERRAIN_FORMS)} "
        f"(|DEG| <= {_LIMITS['slope']:g}, |M| <= {_LIMITS['step']:g} for step/stairs, "
        f"0 < M <= {_LIMITS['rough']:g} for rough/patches; a negative slope, step or stairs "
        "goes down)"
    )


def parse_terrain(spec: str, *, seed: int = 0) -> Terrain:
    """The `Terrain` a spec names; CalfarmError naming the allowed forms if it is malformed."""
    if not isinstance(spec, str):
        raise _bad(str(spec), f"must be a string, got {type(spec).__name__}")
    text = spec.strip().lower()
    if text == "flat":
        return Terrain("flat", 0.0, seed=seed)
    kind, sep, value = text.partition(":")
    if kind not in _LIMITS or not sep:
        raise _bad(spec, f"unknown form {kind!r}" if kind not in _LIMITS else "needs a value")
    try:
        x = float(value)
    except ValueError:
        raise _bad(spec, f"{value!r} is not a number") from None
    lim = _LIMITS[kind]
    if not math.isfinite(x) or x == 0.0 or abs(x) > lim:
        raise _bad(spec, f"{kind} must be non-zero and within +-{lim:g} {_UNITS[kind]}")
    if kind in ("rough", "patches") and x < 0:
        raise _bad(spec, f"{kind} takes a positive amplitude")
    return Terrain(kind, x, seed=seed)


@dataclass
class Terrain:
    """One terrain scene (module docstring); `value` in degrees for slopes, metres otherwise."""

    kind: str
    value: float
    seed: int = 0
    _hfield: NDArray[np.float64] | None = field(default=None, repr=False)
    _hfield_origin: tuple[float, float] = (0.0, 0.0)
    start_m: float = field(init=False, default=START_CLEAR_M)

    @property
    def spec(self) -> str:
        return "flat" if self.kind == "flat" else f"{self.kind}:{self.value:g}"

    def __post_init__(self) -> None:
        # where the feature begins (x, m): a slope, step or stairs at a seeded distance
        self.start_m = START_CLEAR_M
        if self.kind in ("slope", "step", "stairs"):
            jitter = np.random.default_rng((self.seed, 28)).uniform(0.0, START_JITTER_M)
            self.start_m += float(jitter)

    @property
    def start_height_m(self) -> float:
        """Ground height under the start (a slope, step or stairs going down starts on top)."""
        return self.height_m(0.0, 0.0)

    @property
    def rise_m(self) -> float:
        """Height of the plateau after a slope, step or stairs above the floor (0 otherwise)."""
        if self.kind == "slope":
            return SLOPE_RUN_M * math.tan(math.radians(abs(self.value)))
        if self.kind == "step":
            return abs(self.value)
        if self.kind == "stairs":
            return STAIR_COUNT * abs(self.value)
        return 0.0

    @property
    def feature_end_x_m(self) -> float:
        """Where the slope, step, stairs or rough strip ends (x, m): past it, it was crossed."""
        if self.kind == "slope":
            return self.start_m + SLOPE_RUN_M
        if self.kind == "stairs":
            return self.start_m + STAIR_COUNT * STAIR_TREAD_M
        if self.kind == "rough":
            return self.start_m + FEATURE_LEN_M - ROUGH_TAPER_M
        return self.start_m

    def _profile(self, x: float) -> float:
        """Height along x of the slope / step / stairs going up (0 before, rise after)."""
        s = x - self.start_m
        if s <= 0.0:
            return 0.0
        if self.kind == "slope":
            return min(s, SLOPE_RUN_M) * math.tan(math.radians(abs(self.value)))
        if self.kind == "step":
            return abs(self.value) if s <= FEATURE_LEN_M else 0.0
        n = min(int(s // STAIR_TREAD_M) + 1, STAIR_COUNT)
        return n * abs(self.value)

    def height_m(self, x: float, y: float) -> float:
        """Ground height at (x, y) [m, world]."""
        if self.kind == "flat":
            return 0.0
        if self.kind in ("rough", "patches"):
            return self._hfield_height(x, y)
        if abs(y) > HALF_WIDTH_M:
            return 0.0
        end = self.start_m + FEATURE_LEN_M + (SLOPE_RUN_M if self.kind == "slope" else 0.0)
        if self.value > 0:
            return self._profile(x) if x <= end else 0.0
        # going down: the mirror image about the feature's start, the plateau behind the robot
        mirrored = 2.0 * self.start_m - x + (self.feature_end_x_m - self.start_m)
        return self._profile(mirrored) if x >= self.start_m - FEATURE_LEN_M else 0.0

    # -- heightfields ------------------------------------------------------------------------

    def heights(self) -> tuple[NDArray[np.float64], float, float]:
        """(rows along y, columns along x) cell heights [m] and the field's (x0, y0) corner."""
        if self._hfield is None:
            self._hfield, self._hfield_origin = self._make_hfield()
        return self._hfield, *self._hfield_origin

    def _make_hfield(self) -> tuple[NDArray[np.float64], tuple[float, float]]:
        rng = np.random.default_rng((self.seed, 27))
        amp = abs(self.value)
        if self.kind == "rough":
            x0, x1, y0, y1 = -1.0, START_CLEAR_M + FEATURE_LEN_M + 1.0, -HALF_WIDTH_M, HALF_WIDTH_M
        else:
            half = PATCH_FIELD_M / 2
            x0, x1, y0, y1 = -half, half, -half, half
        xs = np.arange(x0, x1 + 1e-9, HFIELD_CELL_M)
        ys = np.arange(y0, y1 + 1e-9, HFIELD_CELL_M)
        gx = np.arange(x0, x1 + ROUGH_GRID_M, ROUGH_GRID_M)
        gy = np.arange(y0, y1 + ROUGH_GRID_M, ROUGH_GRID_M)
        coarse = rng.uniform(-1.0, 1.0, (len(gy), len(gx)))
        fine = _bilinear(coarse, (ys - y0) / ROUGH_GRID_M, (xs - x0) / ROUGH_GRID_M)
        # heights in [0, 2 amp]: +-amp about the rough level amp, so the floor plane never shows
        h = amp * (1.0 + fine)
        if self.kind == "rough":
            a, b = START_CLEAR_M, START_CLEAR_M + FEATURE_LEN_M
            wx = np.clip(np.minimum(xs - a, b - xs) / ROUGH_TAPER_M, 0.0, 1.0)
            wy = np.clip((HALF_WIDTH_M - np.abs(ys)) / ROUGH_TAPER_M, 0.0, 1.0)
            h *= wy[:, None] * wx[None, :]
        else:
            ix = np.floor((xs - x0) / PATCH_M).astype(int)
            iy = np.floor((ys - y0) / PATCH_M).astype(int)
            rough = (iy[:, None] + ix[None, :]) % 2 == 1
            # the tile holding the start is flat, like every other second tile
            start = (int((0 - y0) // PATCH_M) + int((0 - x0) // PATCH_M)) % 2 == 1
            h *= rough != start
        return h, (x0, y0)

    def _hfield_height(self, x: float, y: float) -> float:
        h, x0, y0 = self.heights()
        fx, fy = (x - x0) / HFIELD_CELL_M, (y - y0) / HFIELD_CELL_M
        if not (0.0 <= fx <= h.shape[1] - 1 and 0.0 <= fy <= h.shape[0] - 1):
            return 0.0
        return float(_bilinear(h, np.array([fy]), np.array([fx]))[0, 0])

    # -- MuJoCo ------------------------------------------------------------------------------

    def add_to(self, spec: mujoco.MjSpec, *, friction: tuple[float, float, float]) -> None:
        """The terrain's geoms in `spec`'s world (the floor plane stays where there is none)."""
        world = spec.worldbody
        rgba = [0.62, 0.6, 0.55, 1.0]
        if self.kind == "flat":
            return
        if self.kind in ("rough", "patches"):
            h, x0, y0 = self.heights()
            top = float(h.max()) or 1e-3
            rows, cols = h.shape
            hf = spec.add_hfield(
                name="terrain",
                size=[
                    (cols - 1) * HFIELD_CELL_M / 2,
                    (rows - 1) * HFIELD_CELL_M / 2,
                    top,
                    0.05,
                ],
                nrow=rows,
                ncol=cols,
                userdata=(h / top).ravel().tolist(),
            )
            world.add_geom(
                name="terrain",
                type=mujoco.mjtGeom.mjGEOM_HFIELD,
                hfieldname=hf.name,
                pos=[x0 + (cols - 1) * HFIELD_CELL_M / 2, y0 + (rows - 1) * HFIELD_CELL_M / 2, 0],
                friction=list(friction),
                rgba=rgba,
            )
            return
        for k, (center, half, pitch) in enumerate(self._boxes()):
            quat = np.zeros(4)
            mujoco.mju_axisAngle2Quat(quat, np.array([0.0, 1.0, 0.0]), pitch)
            world.add_geom(
                name=f"terrain_{k}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=list(center),
                size=list(half),
                quat=list(quat),
                friction=list(friction),
                rgba=rgba,
            )

    def _boxes(self) -> list[tuple[tuple[float, float, float], tuple[float, float, float], float]]:
        """(centre, half sizes, pitch about y) of each box, built going up then mirrored."""
        boxes: list[tuple[float, float, float, float, float]] = []  # x0, x1, top, pitch, run
        rise = self.rise_m
        a = self.start_m
        if self.kind == "slope":
            theta = math.radians(abs(self.value))
            boxes.append((a, a + SLOPE_RUN_M, rise, theta, SLOPE_RUN_M))
            boxes.append((a + SLOPE_RUN_M, a + SLOPE_RUN_M + FEATURE_LEN_M, rise, 0.0, 0.0))
        elif self.kind == "step":
            boxes.append((a, a + FEATURE_LEN_M, rise, 0.0, 0.0))
        else:
            for n in range(STAIR_COUNT):
                x0 = a + n * STAIR_TREAD_M
                x1 = x0 + STAIR_TREAD_M if n < STAIR_COUNT - 1 else a + FEATURE_LEN_M
                boxes.append((x0, x1, (n + 1) * abs(self.value), 0.0, 0.0))
        out = []
        span = self.feature_end_x_m - a
        for x0, x1, top, theta, run in boxes:
            if self.value < 0:  # mirror about the feature: x -> 2a + span - x
                x0, x1, theta = 2 * a + span - x1, 2 * a + span - x0, -theta
            if theta == 0.0:
                half = ((x1 - x0) / 2, HALF_WIDTH_M, top / 2)
                out.append((((x0 + x1) / 2, 0.0, top / 2), half, 0.0))
                continue
            # a thin plate whose top face is the slope, 5 cm thick
            t = 0.05
            length = run / math.cos(abs(theta))
            mid_top = np.array([(x0 + x1) / 2, 0.0, top / 2])
            normal = np.array([-math.sin(theta), 0.0, math.cos(theta)])
            centre = mid_top - normal * t / 2
            half = (length / 2, HALF_WIDTH_M, t / 2)
            out.append(((float(centre[0]), 0.0, float(centre[2])), half, -theta))
        return out


def _bilinear(
    grid: NDArray[np.float64], fy: NDArray[np.float64], fx: NDArray[np.float64]
) -> NDArray[np.float64]:
    """grid sampled at fractional (row, column) coordinates fy (n,) x fx (m,): (n, m)."""
    iy = np.clip(np.floor(fy).astype(int), 0, grid.shape[0] - 2)
    ix = np.clip(np.floor(fx).astype(int), 0, grid.shape[1] - 2)
    ty = (fy - iy)[:, None]
    tx = (fx - ix)[None, :]
    g00 = grid[np.ix_(iy, ix)]
    g01 = grid[np.ix_(iy, ix + 1)]
    g10 = grid[np.ix_(iy + 1, ix)]
    g11 = grid[np.ix_(iy + 1, ix + 1)]
    out: NDArray[np.float64] = (
        g00 * (1 - ty) * (1 - tx) + g01 * (1 - ty) * tx + g10 * ty * (1 - tx) + g11 * ty * tx
    )
    return out
