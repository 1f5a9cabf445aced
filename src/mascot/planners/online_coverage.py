"""The leader's online coverage path planner, thesis ch. 5 (Sec. 5.3, Algorithm 1; Sec. 5.5).

Each sample the leader knows the swarm's footprints (the followers report their positions and
altitudes; a footprint is the square of half side z tan(phi/2), Eq. (4.8)). Their union is the
*union shape*. The planner keeps what the swarm has covered on a raster
(`metrics.coverage_grid.CoverageGrid`) and returns the step d = (d_x, d_y) of the leader's next
reference point:

- **lane** (Algorithm 1): d_x = +-dx_max by the direction `flip`; d_y from the percentage p of
  the union shape, projected by (d_x, 0), that overlaps the covered area above it or the area's
  upper border: moving toward it by dy_max (1 - p / L_thr) when p < L_thr, away by
  dy_max p / 100 when p >= H_thr, straight on in between;
- **turn**: when "safedist" (Sec. 5.5, Fig. 5.5.1), the distance from the union shape's extreme
  vertex to the lateral boundary along the line of the union shape's lowest edge, reaches
  `safedist_m`, the swarm goes down (d_y = -dy_max) for ceil(gamma V + rho / |sigma|) steps
  (Eq. (5.6); V the union shape's height, sigma the slope of that boundary segment, rho / |sigma|
  = 0 for a vertical one). d_x follows the segment's slope plus a term that keeps the overlap of
  the union shape with the region beyond the lateral border within [L_thr, H_thr] (the thesis:
  "d_x is proportional to the overlap with the lateral boundary"); then `flip` changes;
- **done**: when the area's lowest edge (horizontal by assumption) is covered, or the union
  shape has passed wholly below it.

Choices where the thesis is open (docs/thesis-notes.md, ch. 5):

- *Which union shapes are "recent"*: the thesis discards from the overall polygon the recent
  union shapes that overlap the current one laterally. Here they are the shapes since the current
  lane's turn began: the overall polygon is what was covered before that turn, so p measures the
  overlap with the previous lanes (or the border), never with the lane being flown.
- *Turn length*: Eq. (5.6) counts ceil(gamma V) steps of d_y = -dy_max, but the reference is
  re-anchored at the leader every sample and the leader is capped at 0.7 m/s (0.07 m per
  sample), so a turn moves the swarm down about 1.05 V at the thesis' gamma = 15, not
  gamma V dy_max = 1.5 V (docs/thesis-notes.md, ch. 5, measured). `turn_end = "overlap"` (the
  default) ends a turn earlier, as soon as the union shape's projected overlap with what was
  covered before the turn falls below the middle of [L_thr, H_thr]; `"steps"` is Eq. (5.6) as
  printed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import shapely
from shapely.geometry.polygon import orient

from mascot.metrics.coverage_grid import CoverageGrid

__all__ = ["ConvexArea", "OnlineCoveragePlanner", "PlannerSettings", "PlannerStep"]

_EPS = 1e-9


@dataclass(frozen=True)
class PlannerSettings:
    """Sec. 5.3, 5.5: steps in m per sample, thresholds in percent."""

    dx_max: float = 0.1
    dy_max: float = 0.1
    l_thr: float = 20.0
    h_thr: float = 60.0
    gamma: float = 15.0
    rho: float = 6.0
    safedist: float = 0.0  # m, turn when safedist <= this
    turn_end: Literal["overlap", "steps"] = "overlap"


class ConvexArea:
    """A convex target polygon with a horizontal lowest edge (Sec. 5.5, assumptions (i), (ii)).

    Raises ValueError (the caller names the key) if the polygon is not convex or its lowest
    edge is not horizontal.
    """

    def __init__(self, polygon: shapely.Polygon) -> None:
        poly = orient(polygon, 1.0)
        if poly.convex_hull.area - poly.area > 1e-9 * poly.area:
            raise ValueError("the polygon is not convex (the online planner needs a convex area)")
        v = np.asarray(poly.exterior.coords)[:-1]
        scale = float(np.ptp(v, axis=0).max())
        low = v[:, 1] <= v[:, 1].min() + 1e-9 * scale
        if low.sum() < 2:
            raise ValueError(
                "its lowest edge is not horizontal: the online planner ends a mission when the "
                "lowest edge is covered (Sec. 5.5); rotate the polygon so one edge lies lowest"
            )
        self.polygon = poly
        self.vertices = v
        self.y_bottom = float(v[:, 1].min())
        self.y_top = float(v[:, 1].max())
        self._a, self._b = v, np.roll(v, -1, axis=0)  # edges a -> b, counter-clockwise

    def crossing(self, y: float) -> tuple[tuple[float, float], tuple[float, float]]:
        """Where the horizontal line at height y (clipped into the area) meets the boundary:
        ((x_left, slope_left), (x_right, slope_right)), slopes sigma = dy/dx of the edges met
        (inf for a vertical edge)."""
        y = min(max(y, self.y_bottom), self.y_top)
        a, b = self._a, self._b
        dy = b[:, 1] - a[:, 1]
        ok = (np.minimum(a[:, 1], b[:, 1]) - _EPS <= y) & (y <= np.maximum(a[:, 1], b[:, 1]) + _EPS)
        ok &= np.abs(dy) > _EPS
        t = (y - a[ok, 1]) / dy[ok]
        x = a[ok, 0] + t * (b[ok, 0] - a[ok, 0])
        dx = b[ok, 0] - a[ok, 0]
        slope = np.where(np.abs(dx) > _EPS, dy[ok] / np.where(np.abs(dx) > _EPS, dx, 1.0), np.inf)
        i, j = int(np.argmin(x)), int(np.argmax(x))
        return (float(x[i]), float(slope[i])), (float(x[j]), float(slope[j]))

    def beyond(self, side: Literal["above", "left", "right"], bounds) -> shapely.Polygon:
        """The region outside the area beyond its upper, left or right boundary, within
        `bounds` (xmin, ymin, xmax, ymax) m of a raster: what "the border" is in Sec. 5.3."""
        xmin, ymin, xmax, ymax = bounds
        v = self.vertices
        if side == "above":
            left = v[np.lexsort((-v[:, 1], v[:, 0]))[0]]  # the leftmost, highest first
            right = v[np.lexsort((-v[:, 1], -v[:, 0]))[0]]
            chain = _chain(v, right, left)  # counter-clockwise: over the top
            ring = [*chain, (xmin, left[1]), (xmin, ymax), (xmax, ymax), (xmax, right[1])]
        else:
            top = v[np.lexsort((v[:, 0] if side == "left" else -v[:, 0], -v[:, 1]))[0]]
            bottom = v[np.lexsort((v[:, 0] if side == "left" else -v[:, 0], v[:, 1]))[0]]
            edge = xmin if side == "left" else xmax
            chain = _chain(v, top, bottom) if side == "left" else _chain(v, bottom, top)
            ring = [*chain, (edge, chain[-1][1]), (edge, chain[0][1])]
        return shapely.Polygon(ring).buffer(0).difference(self.polygon)


def _chain(v: np.ndarray, start: np.ndarray, end: np.ndarray) -> list[tuple[float, float]]:
    """Vertices from `start` to `end` counter-clockwise (both included)."""
    n = len(v)
    i = int(np.flatnonzero((v == start).all(axis=1))[0])
    j = int(np.flatnonzero((v == end).all(axis=1))[0])
    out = [tuple(v[i])]
    while i != j:
        i = (i + 1) % n
        out.append(tuple(v[i]))
    return out


@dataclass(frozen=True)
class PlannerStep:
    """One decision: the step d (2,) m of the reference, the overlap p it was taken on
    (percent; the lateral one during a turn) and the phase."""

    d: np.ndarray
    p: float
    turning: bool
    done: bool


class OnlineCoveragePlanner:
    """Algorithm 1 with the turning manoeuvre of Sec. 5.3/5.5 (module docstring).

    `observe` adds the footprints of a sample to the covered raster; `plan` decides the next
    step. The leader calls `plan` only in the tracking state (in recovery it holds its
    progress, as the ch. 4 leader holds its path progress).
    """

    def __init__(self, area: ConvexArea, settings: PlannerSettings, grid: CoverageGrid) -> None:
        self.area = area
        self.settings = settings
        self.grid = grid
        gb = (grid.x0, grid.y0, grid.x0 + grid.shape[1] * grid.cell_m,
              grid.y0 + grid.shape[0] * grid.cell_m)  # fmt: skip
        self._above = grid.mask_of(area.beyond("above", gb))
        self._side = {+1: grid.mask_of(area.beyond("right", gb)),
                      -1: grid.mask_of(area.beyond("left", gb))}  # fmt: skip
        bottom = grid.inside & (
            grid.y0 + (np.arange(grid.shape[0])[:, None] + 0.5) * grid.cell_m
            < area.y_bottom + grid.cell_m
        )
        self._bottom = bottom
        self.reset()

    def reset(self) -> None:
        self.grid.reset()
        self.flip = 0
        self.turns = 0
        self._turn_left = 0  # steps left in the current turn (0: in a lane)
        self._turn_start = 0  # the overall polygon is what was covered before this step
        self._below = False  # the last union shape lay wholly below the area

    @property
    def direction(self) -> int:
        """+1 left to right (flip even), -1 right to left."""
        return 1 - 2 * (self.flip % 2)

    @property
    def done(self) -> bool:
        """The lowest (horizontal) edge of the area is covered (Sec. 5.5), or the whole union
        shape has passed below it ("until the swarm reaches the bottom of the area"): a cell of
        the edge missed in the last lane is not worth a lane below the area for ever."""
        return self._below or bool(self.grid.first_step[self._bottom].min() >= 0)

    def observe(self, step: int, centres: np.ndarray, half_sides: np.ndarray) -> int:
        """Add the footprints (N, 2) m, (N,) m of sample `step`; newly covered cells."""
        self._below = float(np.max(centres[:, 1] + half_sides)) < self.area.y_bottom
        return self.grid.add_squares(step, centres, half_sides)

    def plan(self, step: int, centres: np.ndarray, half_sides: np.ndarray) -> PlannerStep:
        """The reference step d (m) for the next sample from the union shape at `step`."""
        s, direction = self.settings, self.direction
        if self._turn_left > 0:
            return self._turn(step, centres, half_sides)
        dx = direction * s.dx_max  # Algorithm 1, line 1
        p = 100.0 * self.grid.fraction(
            centres + [dx, 0.0], half_sides, covered_before=self._turn_start, mask=self._above
        )
        dy = 0.0
        if p < s.l_thr:
            dy = s.dy_max * (1.0 - p / s.l_thr)
        elif p >= s.h_thr:
            dy = -s.dy_max * p / 100.0
        safedist, slope = self._safedist(centres, half_sides)
        if safedist <= s.safedist:  # Fig. 5.5.1: begin the turn (touching counts)
            height = float(np.max(centres[:, 1] + half_sides) - np.min(centres[:, 1] - half_sides))
            extra = 0.0 if math.isinf(slope) else s.rho / max(abs(slope), _EPS)
            self._turn_left = max(1, math.ceil(s.gamma * height + extra))  # Eq. (5.6)
            self._turn_start = step
            self.turns += 1
            return self._turn(step, centres, half_sides)
        return PlannerStep(np.array([dx, dy]), p, False, self.done)

    def _safedist(self, centres: np.ndarray, half_sides: np.ndarray) -> tuple[float, float]:
        """Distance from the union shape's extreme vertex (in the direction of travel) to the
        lateral boundary on the line of its lowest edge, m; and that boundary's slope."""
        y_low = float(np.min(centres[:, 1] - half_sides))
        (x_l, s_l), (x_r, s_r) = self.area.crossing(y_low)
        if self.direction > 0:
            return x_r - float(np.max(centres[:, 0] + half_sides)), s_r
        return float(np.min(centres[:, 0] - half_sides)) - x_l, s_l

    def _turn(self, step: int, centres: np.ndarray, half_sides: np.ndarray) -> PlannerStep:
        s, direction = self.settings, self.direction
        # Follow the lateral boundary down: its x shift over one step of d_y (0 if vertical).
        y_low = float(np.min(centres[:, 1] - half_sides))
        side = 1 if direction > 0 else 0
        follow = self.area.crossing(y_low - s.dy_max)[side][0] - self.area.crossing(y_low)[side][0]
        p_lat = 100.0 * self.grid.fraction(centres, half_sides, mask=self._side[direction])
        push = 0.0  # toward the lateral border while its overlap is low, back when high
        if p_lat < s.l_thr:
            push = s.dx_max * (1.0 - p_lat / s.l_thr)
        elif p_lat >= s.h_thr:
            push = -s.dx_max * p_lat / 100.0
        d = np.array([float(np.clip(follow + direction * push, -s.dx_max, s.dx_max)), -s.dy_max])
        self._turn_left -= 1
        if s.turn_end == "overlap":
            below = 100.0 * self.grid.fraction(
                centres + d, half_sides, covered_before=self._turn_start
            )
            if below < 0.5 * (s.l_thr + s.h_thr):
                self._turn_left = 0
        if self._turn_left == 0:
            self.flip += 1  # the next lane's overall polygon is still what the turn began on
        return PlannerStep(d, p_lat, True, self.done)
