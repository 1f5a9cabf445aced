"""Incremental coverage bookkeeping on a raster, for the online coverage planner (thesis ch. 5).

The planner of Sec. 5.3 needs, at every step, the "overall polygon" (what the swarm has covered
so far) grown by the current footprints, and the percentage of overlap p of a candidate "union
shape" (the union of the current footprints shifted by a planned step) with what is already
covered or with a forbidden region (e.g. outside the area, above its upper border). At the end
the metrics of Sec. 5.7 ask for the coverage percentage and the uncovered spots.

A shapely union grown every step costs in proportion to the vertices the covered region has
accumulated, so its cost can grow with the mission (by how much depends on how ragged the
covered region gets: `mascot bench` measures it). `CoverageGrid` keeps instead, for every
cell of a fixed raster, the step at which it was first covered: adding footprints and
measuring an overlap only touch the cells of the squares' bounding window, so the per-step
cost depends on the footprints' sizes, never on the mission length. The covered count is kept
as a running total, so the coverage percentage is O(1).

Conventions (all lengths in metres, areas in m^2):

- the raster covers the area's bounding box grown by `margin_m` on each side, from its lower-left
  corner (x0, y0); cell (iy, ix) has its centre at (x0 + (ix + 0.5) cell_m, y0 + (iy + 0.5) cell_m)
  and arrays are indexed [iy, ix] (shape (ny, nx));
- centre sampling: a cell belongs to a shape when its centre does. Footprints are *closed*
  squares: a centre on a square's edge is inside it (to a tolerance of 1e-9 cell, so that an edge
  computed to lie on a centre is not lost to rounding); the area's boundary also counts as
  inside. The sampling error of an area is thus at most about cell_m / 2 per metre of boundary.
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy import ndimage

__all__ = ["CoverageGrid"]

# Tolerance, in cells, with which a cell centre on a square's edge counts as inside (closed
# squares robust to the rounding of (x - R - x0) / cell).
_EDGE_TOL = 1e-9
# mask_of evaluates at most this many cell centres at once (bounds its temporary memory).
_MASK_CHUNK = 1 << 20


class CoverageGrid:
    """Raster of the target area's bounding box grown by `margin_m` on each side; a cell is
    covered when its centre lies in a footprint (centre sampling).

    Thesis ch. 5: the raster holds the "overall polygon" of Sec. 5.3 (the region covered so
    far, with the step each cell was first covered at), `fraction` is the percentage of overlap
    p of a "union shape" with it, and `coverage_fraction`, `holes` and `coverage_series` are
    the coverage metrics of Sec. 5.7.

    Attributes:
        cell_m: side of a cell, m.
        x0, y0: lower-left corner of the raster, m.
        shape: (ny, nx), cells along y and x.
        inside: (ny, nx) bool, cells whose centre lies in the area (its boundary included).
        first_step: (ny, nx) int64, the step at which each cell was first covered, -1 never.
        area: the target area (shapely Polygon, m).
    """

    def __init__(self, area: shapely.Polygon, *, cell_m: float = 0.25, margin_m: float = 0.0):
        if not np.isfinite(cell_m) or cell_m <= 0:
            raise ValueError(f"cell_m must be a positive length, got {cell_m}")
        if not np.isfinite(margin_m) or margin_m < 0:
            raise ValueError(f"margin_m must be a non-negative length, got {margin_m}")
        if area.is_empty:
            raise ValueError("the target area is empty")
        minx, miny, maxx, maxy = area.bounds
        self.cell_m = float(cell_m)
        self.x0 = float(minx - margin_m)
        self.y0 = float(miny - margin_m)
        nx = max(1, int(np.ceil((maxx - minx + 2 * margin_m) / self.cell_m - _EDGE_TOL)))
        ny = max(1, int(np.ceil((maxy - miny + 2 * margin_m) / self.cell_m - _EDGE_TOL)))
        self.shape = (ny, nx)
        self.area = area
        self._origin = np.array([self.x0, self.y0, self.x0, self.y0])
        self._shift = np.array([-0.5 - _EDGE_TOL] * 2 + [-0.5 + _EDGE_TOL] * 2)
        self.inside = self.mask_of(area)
        self._n_inside = int(np.count_nonzero(self.inside))
        if self._n_inside == 0:
            raise ValueError(f"no cell centre lies in the area: use a cell smaller than {cell_m}")
        self.first_step = np.full(self.shape, -1, dtype=np.int64)
        self.reset()

    def reset(self) -> None:
        """Forget every footprint (a new mission on the same raster)."""
        self.first_step.fill(-1)
        self._covered_inside = 0  # running count of covered inside cells
        self._last_step = -1

    # -- geometry of the raster ---------------------------------------------------------------

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """(nx,) and (ny,) m, the x and y coordinates of the cell centres."""
        ny, nx = self.shape
        return (
            self.x0 + (np.arange(nx) + 0.5) * self.cell_m,
            self.y0 + (np.arange(ny) + 0.5) * self.cell_m,
        )

    def mask_of(self, geometry, *, boundary: bool = True) -> np.ndarray:
        """(ny, nx) bool, cells whose centre lies in a shapely geometry (m).

        Vectorised with `shapely.intersects_xy` (the geometry's boundary counts as inside, as
        for the area and the closed footprints) or, with boundary=False, `shapely.contains_xy`
        (centres on the boundary left out). Only the centres in the geometry's bounding box are
        tested, in chunks, so the cost is that of the box, not of the raster. Build static masks
        (e.g. "outside the area, above its upper border") once and pass them to `fraction`.
        """
        out = np.zeros(self.shape, dtype=bool)
        if geometry.is_empty:
            return out
        test = shapely.intersects_xy if boundary else shapely.contains_xy
        shapely.prepare(geometry)
        ranges = self._box_ranges(np.asarray([geometry.bounds], dtype=np.float64))
        if not ranges:
            return out
        ((ya, yb, xa, xb),) = ranges
        xs, ys = self.cell_centres()
        xs = xs[xa : xb + 1]
        rows = max(1, _MASK_CHUNK // len(xs))
        for a in range(ya, yb + 1, rows):
            b = min(a + rows, yb + 1)
            x = np.broadcast_to(xs, (b - a, len(xs)))
            y = np.broadcast_to(ys[a:b, None], x.shape)
            out[a:b, xa : xb + 1] = test(geometry, x.ravel(), y.ravel()).reshape(x.shape)
        return out

    def _ranges(self, centres, half_sides) -> list[tuple[int, int, int, int]]:
        """(ya, yb, xa, xb), inclusive cell index ranges, of each closed square (centres (N, 2)
        m, half sides (N,) m) that has a cell in the raster, clipped to it.

        The cells along x are those whose centre x0 + (ix + 0.5) cell lies in [x - R, x + R]:
        ix in [ceil((x - R - x0) / cell - 0.5), floor((x + R - x0) / cell - 0.5)], with a
        1e-9-cell tolerance outwards (closed squares, robust to rounding); the same along y.
        """
        c = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
        r = np.asarray(half_sides, dtype=np.float64).reshape(-1, 1)
        if len(r) != len(c):
            raise ValueError(f"{len(c)} centres but {len(r)} half sides")
        if len(c) == 0:
            return []
        if not (np.isfinite(c).all() and np.isfinite(r).all()):
            raise ValueError("centres and half sides must be finite")
        if r.min() < 0:
            raise ValueError("half sides must be non-negative")
        return self._box_ranges(np.concatenate([c - r, c + r], axis=1))

    def _box_ranges(self, boxes: np.ndarray) -> list[tuple[int, int, int, int]]:
        """`_ranges` of the closed boxes (N, 4) [xmin, ymin, xmax, ymax] m."""
        ny, nx = self.shape
        f = (boxes - self._origin) / self.cell_m + self._shift
        idx = np.concatenate([np.ceil(f[:, :2]), np.floor(f[:, 2:])], axis=1)
        # Clipped before the cast (no overflow for far boxes): lo in [0, n], hi in [-1, n - 1].
        idx = np.minimum(np.maximum(idx, (0, 0, -1, -1)), (nx, ny, nx - 1, ny - 1))
        return [
            (ya, yb, xa, xb)
            for xa, ya, xb, yb in idx.astype(np.int64).tolist()
            if xa <= xb and ya <= yb
        ]

    @staticmethod
    def _union(ranges: list[tuple[int, int, int, int]]) -> tuple[tuple[slice, slice], np.ndarray]:
        """The bounding window (slices of the raster) of non-empty ranges, and the union of the
        squares as a bool array over it."""
        ya, yb = min(q[0] for q in ranges), max(q[1] for q in ranges)
        xa, xb = min(q[2] for q in ranges), max(q[3] for q in ranges)
        union = np.zeros((yb - ya + 1, xb - xa + 1), dtype=bool)
        for a, b, c, d in ranges:
            union[a - ya : b - ya + 1, c - xa : d - xa + 1] = True
        return (slice(ya, yb + 1), slice(xa, xb + 1)), union

    # -- per step ---------------------------------------------------------------------------

    def add_squares(self, step: int, centres: np.ndarray, half_sides: np.ndarray) -> int:
        """Mark every cell of every closed square (centres (N, 2) m, half sides R = z tan(phi/2)
        (N,) m) as covered at `step` if it was not covered before: the "overall polygon" of
        Sec. 5.3 grows by the current footprints. Returns the number of cells inside the area
        that this call covered for the first time (times cell_m^2: the new area, m^2).

        Parts of a square outside the raster are ignored. Steps are integers >= 0, never
        decreasing from one call to the next (several calls at one step are fine), so that
        `first_step` is the first step. The work is one pass over the squares' bounding window
        when they overlap enough for it to be smaller than their summed cells, else one pass
        over each square: either way bounded by the footprints, not by the mission.
        """
        step = int(step)
        if step < 0:
            raise ValueError(f"steps are >= 0, got {step}")
        if step < self._last_step:
            raise ValueError(f"step {step} after step {self._last_step}: steps never decrease")
        self._last_step = step
        ranges = self._ranges(centres, half_sides)
        if not ranges:
            return 0
        cells = sum((b - a + 1) * (d - c + 1) for a, b, c, d in ranges)
        ya, yb = min(q[0] for q in ranges), max(q[1] for q in ranges)
        xa, xb = min(q[2] for q in ranges), max(q[3] for q in ranges)
        if (yb - ya + 1) * (xb - xa + 1) <= cells:  # overlapping squares: one pass, the window
            window, union = self._union(ranges)
            parts = [(window, union)]
        else:  # scattered squares: one pass each
            parts = [((slice(a, b + 1), slice(c, d + 1)), None) for a, b, c, d in ranges]
        new_inside = 0
        for window, union in parts:
            sub = self.first_step[window]
            new = sub < 0
            if union is not None:
                new &= union
            new_inside += int(np.count_nonzero(new & self.inside[window]))
            np.copyto(sub, step, where=new)
        self._covered_inside += new_inside
        return new_inside

    def fraction(
        self,
        centres: np.ndarray,
        half_sides: np.ndarray,
        *,
        covered_before: int | None = None,
        mask: np.ndarray | None = None,
    ) -> float:
        """Fraction in [0, 1] of the cells of the union of the closed squares (centres (N, 2) m,
        half sides (N,) m; within the raster) that were first covered at a step
        < `covered_before` (if given) or are True in `mask` ((ny, nx) bool, if given).

        This is the percentage of overlap p of Sec. 5.3 (as a fraction) of a "union shape",
        e.g. the current footprints shifted by a planned step, with the "overall polygon" as it
        was before step `covered_before` (pass the current step to count what earlier steps
        covered, step + 1 to include the current one) and/or with a static region such as
        `mask_of(outside the area, above its upper border)`. 0.0 when the union holds no cell
        of the raster. Only the union's bounding window is touched.
        """
        if covered_before is None and mask is None:
            raise ValueError("give covered_before (a step), mask, or both")
        if mask is not None:
            mask = np.asarray(mask, dtype=bool)  # no copy for a bool array
            if mask.shape != self.shape:
                raise ValueError(f"mask has shape {mask.shape}, the raster {self.shape}")
        ranges = self._ranges(centres, half_sides)
        if not ranges:
            return 0.0
        window, union = self._union(ranges)
        if covered_before is not None:
            sub = self.first_step[window]
            hit = (sub >= 0) & (sub < covered_before)
            if mask is not None:
                hit |= mask[window]
        else:
            hit = mask[window]
        return int(np.count_nonzero(hit & union)) / int(np.count_nonzero(union))

    # -- metrics (Sec. 5.7) -----------------------------------------------------------------

    @property
    def covered_cells(self) -> int:
        """Cells inside the area covered so far (a running count: O(1))."""
        return self._covered_inside

    @property
    def covered_area_m2(self) -> float:
        """Covered area of the target, m^2 (covered inside cells times cell_m^2)."""
        return self._covered_inside * self.cell_m**2

    @property
    def coverage_fraction(self) -> float:
        """Coverage percentage of Sec. 5.7 as a fraction in [0, 1]: covered inside cells over
        inside cells (O(1))."""
        return self._covered_inside / self._n_inside

    def covered_mask(self) -> np.ndarray:
        """(ny, nx) bool, cells inside the area and covered."""
        return self.inside & (self.first_step >= 0)

    def holes(self) -> tuple[int, float]:
        """(count, total area m^2) of the uncovered spots: the connected components of the
        inside cells not covered (`scipy.ndimage.label`), holes proper and gaps along the
        area's border alike.

        Connectivity 4 (cells sharing an edge): two uncovered cells that touch only at a corner
        are two spots. The footprints are closed, so the uncovered set is open and two pieces
        of it meeting at a point are not connected; with 4-connectivity for the uncovered cells
        the covered ones are 8-connected, the consistent pairing of digital topology, and a
        diagonal crack of uncovered cells is counted per cell, never merged into one spot.
        """
        free = self.inside & (self.first_step < 0)
        _, count = ndimage.label(free)  # default structure in 2-D: the 4-neighbourhood
        return int(count), float(np.count_nonzero(free) * self.cell_m**2)

    def coverage_series(self, n_steps: int) -> np.ndarray:
        """(n_steps,) covered fraction of the area after each step 0..n_steps-1 (the coverage
        percentage of Sec. 5.7 over time), from `first_step` by a bincount: computed once, at
        the end, in one pass over the raster. Cells first covered at a step >= n_steps are not
        counted."""
        n_steps = int(n_steps)
        if n_steps < 0:
            raise ValueError(f"n_steps must be >= 0, got {n_steps}")
        steps = self.first_step[self.inside]
        steps = steps[(steps >= 0) & (steps < n_steps)]
        return np.cumsum(np.bincount(steps, minlength=n_steps)[:n_steps]) / self._n_inside
