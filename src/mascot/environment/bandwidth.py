"""Available network bandwidth over the area and the altitude reference it induces.

The thesis models bandwidth as a measurable disturbance that varies in space and is constant in
time and altitude, drawn uniformly in [b_min, b_max] over the area (Sec. 4.6). We draw one value
per node of a square grid (seeded) and either hold it over the cell ("nearest") or interpolate
bilinearly between nodes ("linear", the default): with |u_z| <= 0.1 m/s a drone cannot follow
steps of several metres between neighbouring cells, so a continuous field makes the altitude
tracking claim of Fig. 4.6.6 testable while keeping the same marginal distribution at the nodes.

The other profiles are exact functions of (x, y): the abrupt steps of Sec. 5.6.3 (`StepField`,
Cases 1 and 2) and the Gaussian hotspots of Eq. (6.6) (`HotspotField`). `SampledField` pairs
such a function with its values on grid nodes, so every swarm field offers the same two things:
`field(x, y)` (kbit/s, vectorised) and `values[iy, ix]` on nodes `x0 + ix*cell_m`,
`y0 + iy*cell_m` (the `bandwidth_grid` the traces store for plots).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numba import njit

__all__ = ["BandwidthField", "HotspotField", "SampledField", "StepField", "reference_altitude"]


def _grid_nodes(
    bounds: tuple[float, float, float, float], cell_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """x (nx,) and y (ny,) m of the nodes spaced `cell_m` from (xmin, ymin) that cover `bounds`
    (the last node may lie beyond xmax, ymax)."""
    xmin, ymin, xmax, ymax = bounds
    nx = int(np.ceil((xmax - xmin) / cell_m)) + 1
    ny = int(np.ceil((ymax - ymin) / cell_m)) + 1
    return xmin + cell_m * np.arange(nx), ymin + cell_m * np.arange(ny)


@njit(cache=True)
def _interpolate(values, x0, y0, cell, nearest, xs, ys):  # pragma: no cover (compiled)
    """`BandwidthField.__call__` point by point, compiled (a swarm samples its field at every
    control step: NumPy's per-call overhead on a few points cost more than the arithmetic).
    Points are clipped onto the grid; bilinear between the four nodes around, or the nearest
    node (round half to even, as NumPy's rint)."""
    ny, nx = values.shape
    out = np.empty(len(xs))
    for i in range(len(xs)):
        fx = min(max((xs[i] - x0) / cell, 0.0), nx - 1.0)
        fy = min(max((ys[i] - y0) / cell, 0.0), ny - 1.0)
        if nearest:
            out[i] = values[int(np.rint(fy)), int(np.rint(fx))]
            continue
        ix = min(int(fx), nx - 2)
        iy = min(int(fy), ny - 2)
        tx, ty = fx - ix, fy - iy
        out[i] = (1 - ty) * ((1 - tx) * values[iy, ix] + tx * values[iy, ix + 1]) + ty * (
            (1 - tx) * values[iy + 1, ix] + tx * values[iy + 1, ix + 1]
        )
    return out


@dataclass(frozen=True)
class BandwidthField:
    """Bandwidth in kbit/s on grid nodes `values[iy, ix]` at x = x0 + ix*cell, y = y0 + iy*cell."""

    values: np.ndarray
    x0: float
    y0: float
    cell_m: float
    interpolation: Literal["linear", "nearest"] = "linear"

    @classmethod
    def uniform_random(
        cls,
        bounds: tuple[float, float, float, float],
        *,
        cell_m: float,
        b_min: float,
        b_max: float,
        rng: np.random.Generator,
        interpolation: Literal["linear", "nearest"] = "linear",
    ) -> BandwidthField:
        """Uniform random values in [b_min, b_max] kbit/s on nodes covering `bounds` m."""
        xs, ys = _grid_nodes(bounds, cell_m)
        values = rng.uniform(b_min, b_max, size=(len(ys), len(xs)))
        return cls(values, float(bounds[0]), float(bounds[1]), float(cell_m), interpolation)

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bandwidth at points (x, y) m, kbit/s; points outside the grid take the border value."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if x.shape != y.shape:
            x, y = np.broadcast_arrays(x, y)
        shape = x.shape
        xs, ys = x.ravel(), y.ravel()  # views where the points are contiguous already
        out = _interpolate(self._nodes, self.x0, self.y0, self.cell_m, self._nearest, xs, ys)
        return out.reshape(shape)[()]  # a scalar for scalar points

    @property
    def _nodes(self) -> np.ndarray:
        return np.ascontiguousarray(self.values, dtype=float)

    @property
    def _nearest(self) -> bool:
        return self.interpolation == "nearest"


@dataclass(frozen=True)
class HotspotField:
    """Bandwidth as a sum of Gaussian hotspots over a base value, Eq. (6.6):
    b(p) = b_base + sum_j b_j exp(-||p_xy - c_j||^2 / (2 sigma_j^2)), in the unit of `base`
    and `peaks` (kbit/s beside the ch. 4 fields; the ch. 6 scenarios use the thesis'
    scaled-down unit, read as Mbit/s).

    centres (H, 2) m; peaks (H,); sigmas (H,) m.
    """

    base: float
    centres: np.ndarray
    peaks: np.ndarray
    sigmas: np.ndarray

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bandwidth at points (x, y) m (any common shape)."""
        x, y = np.asarray(x, dtype=float)[..., None], np.asarray(y, dtype=float)[..., None]
        c = np.asarray(self.centres, dtype=float)
        d2 = (x - c[:, 0]) ** 2 + (y - c[:, 1]) ** 2
        s2 = 2.0 * np.asarray(self.sigmas, dtype=float) ** 2
        return self.base + np.sum(np.asarray(self.peaks, dtype=float) * np.exp(-d2 / s2), axis=-1)

    def on_grid(self, bounds: tuple[float, float, float, float], cell_m: float) -> BandwidthField:
        """The field sampled on grid nodes over `bounds`, interpolated bilinearly between them
        (an approximation; `SampledField.over` keeps the exact function instead)."""
        grid = SampledField.over(self, bounds, cell_m)
        return BandwidthField(grid.values, grid.x0, grid.y0, grid.cell_m)


@dataclass(frozen=True)
class StepField:
    """Two bandwidth levels either side of a straight boundary, Sec. 5.6.3 Cases 1 and 2.

    b(p) = low + (high - low) t(s), with s = n . (p_xy - p0) m the signed distance of p from the
    boundary through `point` p0 whose unit `normal` n points to the `high` side. With
    `transition_m` = 0, t is the thesis' abrupt step: 0 below, 1 above, 1/2 on the boundary
    itself; with `transition_m` = w > 0, the linear ramp t = clip(1/2 + s / w, 0, 1), w m wide
    and centred on the boundary. `low` and `high` in kbit/s; every value lies in [low, high].
    """

    low: float
    high: float
    point: tuple[float, float]
    normal: tuple[float, float]
    transition_m: float = 0.0

    def __post_init__(self) -> None:
        if not np.isclose(np.hypot(*self.normal), 1.0):
            raise ValueError(f"normal: must be a unit vector, got {self.normal}")
        if self.transition_m < 0:
            raise ValueError(f"transition_m: must be >= 0, got {self.transition_m}")

    @classmethod
    def diagonal(
        cls,
        bounds: tuple[float, float, float, float],
        *,
        low: float,
        high: float,
        transition_m: float = 0.0,
    ) -> StepField:
        """Case 1: `high` kbit/s above-left of the diagonal of `bounds` m from its lower-left to
        its upper-right corner, `low` below-right of it."""
        xmin, ymin, xmax, ymax = bounds
        w, h = xmax - xmin, ymax - ymin
        d = np.hypot(w, h)
        return cls(low, high, (xmin, ymin), (-h / d, w / d), transition_m)

    @classmethod
    def horizontal(
        cls,
        bounds: tuple[float, float, float, float],
        *,
        low: float,
        high: float,
        transition_m: float = 0.0,
    ) -> StepField:
        """Case 2: `high` kbit/s above the mid-height of `bounds` m, `low` below it."""
        xmin, ymin, _, ymax = bounds
        return cls(low, high, (xmin, (ymin + ymax) / 2.0), (0.0, 1.0), transition_m)

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bandwidth at points (x, y) m (any common shape), kbit/s."""
        (px, py), (nx, ny) = self.point, self.normal
        s = nx * (np.asarray(x, dtype=float) - px) + ny * (np.asarray(y, dtype=float) - py)
        w = self.transition_m
        if w == 0:
            t = np.heaviside(s, 0.5)
        else:  # (the inner clip keeps s / w finite however small w is)
            t = np.clip(0.5 + np.clip(s, -w, w) / w, 0.0, 1.0)
        # minimum: low + (high - low) may round one ulp above high.
        return np.minimum(self.low + (self.high - self.low) * t, self.high)


@dataclass(frozen=True)
class SampledField:
    """An exact bandwidth function kbit/s of (x, y) m, with its values on grid nodes for plots.

    `field(x, y)` evaluates `function` exactly (never the samples); `values[iy, ix]` is
    `function` at x = x0 + ix*cell_m, y = y0 + iy*cell_m, the nodes covering the bounds that
    `BandwidthField` uses, stored by the traces as `bandwidth_grid`.
    """

    function: Callable[[np.ndarray, np.ndarray], np.ndarray]
    values: np.ndarray
    x0: float
    y0: float
    cell_m: float

    @classmethod
    def over(
        cls,
        function: Callable[[np.ndarray, np.ndarray], np.ndarray],
        bounds: tuple[float, float, float, float],
        cell_m: float,
    ) -> SampledField:
        """`function` with its samples on nodes spaced `cell_m` m covering `bounds` m."""
        xs, ys = _grid_nodes(bounds, cell_m)
        gx, gy = np.meshgrid(xs, ys)
        return cls(function, function(gx, gy), float(bounds[0]), float(bounds[1]), float(cell_m))

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bandwidth at points (x, y) m (any common shape), kbit/s."""
        return self.function(x, y)


def reference_altitude(
    b: np.ndarray | float, *, b_min: float, b_max: float, z_min: float, z_max: float
) -> np.ndarray:
    """Reference altitude from the available bandwidth, Eq. (4.19), m.

    z-bar(b) = z_min for b < b_min, S b + z_max - S b_max in between, z_max for b > b_max, with
    S = (z_max - z_min) / (b_max - b_min): monotone, saturated, continuous.
    """
    slope = (z_max - z_min) / (b_max - b_min)
    # minimum(maximum()) is np.clip without its Python wrapper: agents call this per sample.
    return np.minimum(
        np.maximum(slope * np.asarray(b, dtype=float) + z_max - slope * b_max, z_min), z_max
    )
