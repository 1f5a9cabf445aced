"""Available network bandwidth over the area and the altitude reference it induces.

The thesis models bandwidth as a measurable disturbance that varies in space and is constant in
time and altitude, drawn uniformly in [b_min, b_max] over the area (Sec. 4.6). We draw one value
per node of a square grid (seeded) and either hold it over the cell ("nearest") or interpolate
bilinearly between nodes ("linear", the default): with |u_z| <= 0.1 m/s a drone cannot follow
steps of several metres between neighbouring cells, so a continuous field makes the altitude
tracking claim of Fig. 4.6.6 testable while keeping the same marginal distribution at the nodes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

__all__ = ["BandwidthField", "HotspotField", "reference_altitude"]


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
        xmin, ymin, xmax, ymax = bounds
        nx = int(np.ceil((xmax - xmin) / cell_m)) + 1
        ny = int(np.ceil((ymax - ymin) / cell_m)) + 1
        values = rng.uniform(b_min, b_max, size=(ny, nx))
        return cls(values, float(xmin), float(ymin), float(cell_m), interpolation)

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bandwidth at points (x, y) m, kbit/s; points outside the grid take the border value."""
        ny, nx = self.values.shape
        fx = np.clip((np.asarray(x, dtype=float) - self.x0) / self.cell_m, 0.0, nx - 1.0)
        fy = np.clip((np.asarray(y, dtype=float) - self.y0) / self.cell_m, 0.0, ny - 1.0)
        if self.interpolation == "nearest":
            return self.values[np.rint(fy).astype(int), np.rint(fx).astype(int)]
        ix = np.minimum(fx.astype(int), nx - 2)
        iy = np.minimum(fy.astype(int), ny - 2)
        tx, ty = fx - ix, fy - iy
        v = self.values
        return (1 - ty) * ((1 - tx) * v[iy, ix] + tx * v[iy, ix + 1]) + ty * (
            (1 - tx) * v[iy + 1, ix] + tx * v[iy + 1, ix + 1]
        )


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
        """The field sampled on grid nodes over `bounds` (for plots and the grid-based code)."""
        xmin, ymin, xmax, ymax = bounds
        xs = xmin + cell_m * np.arange(int(np.ceil((xmax - xmin) / cell_m)) + 1)
        ys = ymin + cell_m * np.arange(int(np.ceil((ymax - ymin) / cell_m)) + 1)
        gx, gy = np.meshgrid(xs, ys)
        return BandwidthField(self(gx, gy), float(xmin), float(ymin), float(cell_m))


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
