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

Beyond the thesis, `stay_inside` (the default; docs/thesis-notes.md, ch. 5, measured): as
printed, nothing stops a turn at the lowest edge, so turns overshoot below the area, lanes are
flown outside it and the end rule fires with a hole still open just above the edge. With it:

- *the floor*: no step takes the union shape's lowest edge below the area's; a turn that
  reaches it ends there (on a sloped border's corner it goes on along the floor while the edge
  ahead is open), and a turn goes on down to it when only one lane is left (the strip below
  the lane above, less the L_thr overlap, fits one union shape);
- *the leader inside*: its reference is projected into the area shrunk by `leader_margin`, and
  a lane also ends where the leader cannot advance (except on an upper border sloping down
  ahead, along which it slides down: the wedge below a pentagon's side vertex);
- *side vertices*: safedist is measured to the border's farthest point within the union
  shape's height band, not on its lowest edge's line, so a border narrowing downward below a
  vertex does not end the lane before the wedge at the vertex is covered;
- *the end*: when a lane flown along the lowest edge reaches the side; if it left more than
  `BACK_M` of the edge behind it open, one lane back along the floor first (once).

`cleanup` (off by default) then flies the leader to each hole left.

Choices where the thesis is open (docs/thesis-notes.md, ch. 5):

- *Which union shapes are "recent"*: the thesis discards from the overall polygon the recent
  union shapes that overlap the current one laterally. Here they are the shapes since the current
  lane's turn began: the overall polygon is what was covered before that turn, so p measures the
  overlap with the previous lanes (or the border), never with the lane being flown.
- *Turn length*: Eq. (5.6) counts ceil(gamma V) steps of d_y = -dy_max, but the reference is
  re-anchored at the leader every sample and the leader is capped at 0.7 m/s (0.07 m per
  sample), so a turn moves the swarm down about 1.05 V at the thesis' gamma = 15, not
  gamma V dy_max = 1.5 V (docs/thesis-notes.md, ch. 5, measured): the printed turn leaves
  almost no strip. `turn_end = "steps"` (the default) is Eq. (5.6) as printed: over four convex
  shapes, N = 3 and 6 and 5 seeds it finished sooner than `"overlap"` in 7 of 8 cases at the
  same coverage (`ch5_turn_rule_sweep`). `"overlap"` ends a turn earlier, as soon as the union
  shape's projected overlap with what was covered before the turn falls below the middle of
  [L_thr, H_thr].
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
# stay_inside: a lowest lane that leaves more of the lowest edge open behind it than this, m,
# is followed by one lane back along the floor (four 0.25 m cells: a corner's last cells, which
# the footprints of a lane already on the floor cover, do not cost a lane).
BACK_M = 1.0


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
    turn_end: Literal["overlap", "steps"] = "steps"
    stay_inside: bool = True  # beyond the thesis: the floor, the leader's margin, the end rule
    leader_margin: float = 1.0  # m, how far inside the area the leader's reference is kept
    cleanup: bool = False  # beyond the thesis: after the sweep, fly to the holes left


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

    def contains(self, x: float, y: float) -> bool:
        """Whether (x, y) m lies in the area, its boundary included (left of every edge)."""
        a, b = self._a, self._b
        cross = (b[:, 0] - a[:, 0]) * (y - a[:, 1]) - (b[:, 1] - a[:, 1]) * (x - a[:, 0])
        return bool(np.all(cross >= -_EPS * max(1.0, float(np.abs(a).max()))))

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

    def extent(self, y_low: float, y_high: float) -> tuple[float, float]:
        """(x_min, x_max) m of the area within the height band [y_low, y_high] (clipped into
        the area): reached at the band's ends or at a vertex inside it (the area is convex)."""
        (x_l, _), (x_r, _) = self.crossing(y_low)
        (x_l2, _), (x_r2, _) = self.crossing(y_high)
        v = self.vertices
        vx = v[(v[:, 1] > y_low) & (v[:, 1] < y_high), 0]
        return min(x_l, x_l2, *vx), max(x_r, x_r2, *vx)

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
    progress, as the ch. 4 leader holds its path progress). Row 0 of `centres` is the leader.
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
        self._bottom_idx = np.flatnonzero(bottom)
        self._bottom_x = grid.cell_centres()[0][np.nonzero(bottom)[1]]
        self._inner = _inner(area, settings.leader_margin) if settings.stay_inside else None
        self.reset()

    def reset(self) -> None:
        self.grid.reset()
        self.flip = 0
        self.turns = 0
        self._turn_left = 0  # steps left in the current turn (0: in a lane)
        self._turn_start = 0  # the overall polygon is what was covered before this step
        self._below = False  # the last union shape lay wholly below the area
        self._swept = False  # stay_inside: the lowest lane reached the side
        self._back = False  # stay_inside: the lane back along the floor has begun
        self._turn_low = self._turn_height = 0.0  # the union shape's y_low and V at turn start
        self._target: tuple[int, int] | None = None  # cleanup: the hole flown to (cell index)
        self._skipped: set[tuple[int, int]] = set()  # cleanup: holes the leader cannot reach
        self._cleaned = False

    @property
    def direction(self) -> int:
        """+1 left to right (flip even), -1 right to left."""
        return 1 - 2 * (self.flip % 2)

    @property
    def swept(self) -> bool:
        """The sweep is over. As printed (`stay_inside = False`): the lowest (horizontal) edge
        of the area is covered (Sec. 5.5), or the whole union shape has passed below it ("until
        the swarm reaches the bottom of the area"). With `stay_inside`: a lane flown along the
        lowest edge has reached the lateral border, so the strip above the edge is covered from
        inside and no hole is left just above it."""
        if self.settings.stay_inside:
            return self._swept
        return self._below or bool(self.grid.first_step[self._bottom].min() >= 0)

    @property
    def done(self) -> bool:
        """The mission is over: swept and, with `cleanup`, every reachable hole flown to."""
        return self.swept and (not self.settings.cleanup or self._cleaned)

    def observe(self, step: int, centres: np.ndarray, half_sides: np.ndarray) -> int:
        """Add the footprints (N, 2) m, (N,) m of sample `step`; newly covered cells."""
        self._below = float(np.max(centres[:, 1] + half_sides)) < self.area.y_bottom
        return self.grid.add_squares(step, centres, half_sides)

    def plan(self, step: int, centres: np.ndarray, half_sides: np.ndarray) -> PlannerStep:
        """The reference step d (m) for the next sample from the union shape at `step`."""
        s, direction = self.settings, self.direction
        if s.cleanup and self.swept:
            return self._cleanup(centres[0])
        if s.stay_inside and self._swept:  # the stop rule ends the mission at this sample
            return PlannerStep(np.zeros(2), 0.0, False, True)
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
        # Fig. 5.5.1: begin the turn (touching counts); or the leader's reference cannot advance.
        if safedist <= s.safedist or self._leader_at_side(centres, half_sides, dx):
            if s.stay_inside and self._at_floor(centres, half_sides):
                # The lowest lane is flown (no turn below the area), unless it left more than
                # BACK_M of the lowest edge behind it open: then one lane back along the floor
                # (once: a corner no footprint reaches from inside must not keep it going).
                behind = self._bottom_open(centres, half_sides, -direction)
                if self._back or behind < BACK_M:
                    self._swept = True
                    return self.plan(step, centres, half_sides)
                self._back = True
            height = float(np.max(centres[:, 1] + half_sides) - np.min(centres[:, 1] - half_sides))
            self._turn_low = float(np.min(centres[:, 1] - half_sides))
            self._turn_height = height
            extra = 0.0 if math.isinf(slope) else s.rho / max(abs(slope), _EPS)
            self._turn_left = max(1, math.ceil(s.gamma * height + extra))  # Eq. (5.6)
            self._turn_start = step
            self.turns += 1
            return self._turn(step, centres, half_sides)
        d = self._keep_inside(centres, half_sides, np.array([dx, dy]))
        return PlannerStep(d, p, False, self.done)

    def _safedist(self, centres: np.ndarray, half_sides: np.ndarray) -> tuple[float, float]:
        """Distance from the union shape's extreme vertex (in the direction of travel) to the
        lateral boundary, m; and the boundary's slope on the line of the shape's lowest edge.

        As printed the boundary is taken on that line. With `stay_inside` it is the boundary's
        farthest point within the shape's height band (the band's ends and the area's vertices
        inside it), so a border that narrows downward below a side vertex does not end the lane
        before the footprint has reached the vertex (the wedge there would be left uncovered).
        """
        y_low = float(np.min(centres[:, 1] - half_sides))
        (x_l, s_l), (x_r, s_r) = self.area.crossing(y_low)
        if self.settings.stay_inside:
            x_l, x_r = self.area.extent(y_low, float(np.max(centres[:, 1] + half_sides)))
        if self.direction > 0:
            return x_r - float(np.max(centres[:, 0] + half_sides)), s_r
        return float(np.min(centres[:, 0] - half_sides)) - x_l, s_l

    def _leader_at_side(self, centres: np.ndarray, half_sides: np.ndarray, dx: float) -> bool:
        """stay_inside: the leader's next reference would leave the inner area sideways, at a
        border that does not widen below the leader or with the union shape on the floor (on
        an upper border sloping down ahead, such as a pentagon's above its side vertex,
        `_keep_inside` slides the reference down along it: turning there would leave the
        wedge below the side vertex uncovered)."""
        if self._inner is None:
            return False
        leader = centres[0]
        (x_l, s_l), (x_r, s_r) = self._inner.crossing(float(leader[1]))
        if dx > 0:
            blocked, widens = leader[0] + dx > x_r, -math.inf < s_r < 0
        else:
            blocked, widens = leader[0] + dx < x_l, 0 < s_l < math.inf
        return bool(blocked and (not widens or self._at_floor(centres, half_sides)))

    def _at_floor(self, centres: np.ndarray, half_sides: np.ndarray) -> bool:
        """The union shape's lowest edge is on the area's lowest edge (within one step)."""
        y_low = float(np.min(centres[:, 1] - half_sides))
        return y_low <= self.area.y_bottom + self.settings.dy_max + _EPS

    def _keep_inside(
        self, centres: np.ndarray, half_sides: np.ndarray, d: np.ndarray
    ) -> np.ndarray:
        """stay_inside: the step d with the leader's reference projected into the area shrunk
        by `leader_margin` (each component within its step bound) and the floor: the union
        shape does not descend below the area's lowest edge."""
        if self._inner is None:
            return d
        s = self.settings
        target = centres[0] + d
        if not self._inner.contains(*target):
            ring = self._inner.polygon.exterior
            q = ring.interpolate(ring.project(shapely.Point(target)))
            d = np.array([q.x, q.y]) - centres[0]
        d = np.clip(d, [-s.dx_max, -s.dy_max], [s.dx_max, s.dy_max])
        # The floor last: projecting the leader off a sloped upper side may point down.
        y_low = float(np.min(centres[:, 1] - half_sides))
        d[1] = max(d[1], min(self.area.y_bottom - y_low, 0.0))
        return d

    def _bottom_open(self, centres: np.ndarray, half_sides: np.ndarray, direction: int) -> float:
        """How much of the lowest edge beyond the union shape, toward +x (direction +1) or -x,
        is not covered yet, m (its open cells' width; 0 when it is all covered)."""
        open_ = self.grid.first_step.ravel()[self._bottom_idx] < 0
        if direction > 0:
            ahead = self._bottom_x > float(np.max(centres[:, 0] + half_sides))
        else:
            ahead = self._bottom_x < float(np.min(centres[:, 0] - half_sides))
        return float(np.count_nonzero(open_ & ahead)) * self.grid.cell_m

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
        if s.stay_inside:
            # A lane fitting between the floor and the lane above (overlapping it by L_thr) is
            # the last one: the turn goes on down to the floor, so the lowest strip is flown
            # from inside in one lane.
            last = self._turn_low - self.area.y_bottom <= self._turn_height * (1 - s.l_thr / 100)
            if last:
                self._turn_left = max(self._turn_left, 1)
            if y_low + d[1] < self.area.y_bottom:
                # On the floor: along it toward the side while the lowest edge ahead is open
                # and the leader can go on (a sloped border's corner), then the lane.
                open_ahead = self._bottom_open(centres, half_sides, direction) > 0
                can_go_on = not self._leader_at_side(centres, half_sides, direction * s.dx_max)
                if open_ahead and can_go_on:
                    d[0] = direction * s.dx_max
                    self._turn_left = max(self._turn_left, 1)
                else:
                    self._turn_left = 0
            d = self._keep_inside(centres, half_sides, d)
        if self._turn_left == 0:
            self.flip += 1  # the next lane's overall polygon is still what the turn began on
        return PlannerStep(d, p_lat, True, self.done)

    def _cleanup(self, leader: np.ndarray) -> PlannerStep:
        """After the sweep (`cleanup`): toward the nearest cell of the area not covered yet, the
        point of the inner area nearest to it; a hole the leader has reached without covering
        it (a corner its footprint cannot reach from inside) is given up. The floor does not
        apply: a hole is flown to wherever it is."""
        s, grid = self.settings, self.grid
        while True:
            if self._target is None or grid.first_step[self._target] >= 0:
                self._target = self._nearest_hole(leader)
                if self._target is None:
                    self._cleaned = True
                    return PlannerStep(np.zeros(2), 0.0, False, True)
            xs, ys = grid.cell_centres()
            goal = np.array([xs[self._target[1]], ys[self._target[0]]])
            if self._inner is not None and not self._inner.contains(*goal):
                ring = self._inner.polygon.exterior
                q = ring.interpolate(ring.project(shapely.Point(goal)))
                goal = np.array([q.x, q.y])
            gap = goal - leader
            if np.hypot(*gap) > _REACHED_M:
                return PlannerStep(
                    np.clip(gap, [-s.dx_max, -s.dy_max], [s.dx_max, s.dy_max]), 0.0, False, False
                )
            self._skipped.add(self._target)
            self._target = None

    def _nearest_hole(self, leader: np.ndarray) -> tuple[int, int] | None:
        grid = self.grid
        open_ = grid.inside & (grid.first_step < 0)
        for cell in self._skipped:
            open_[cell] = False
        iy, ix = np.nonzero(open_)
        if len(iy) == 0:
            return None
        xs, ys = grid.cell_centres()
        k = int(np.argmin((xs[ix] - leader[0]) ** 2 + (ys[iy] - leader[1]) ** 2))
        return int(iy[k]), int(ix[k])


# The leader counts as at a clean-up hole within this distance of it (its NMPC tracks a moving
# reference with a lag of a few decimetres at 0.1 m per sample).
_REACHED_M = 0.5


def _inner(area: ConvexArea, margin: float) -> ConvexArea:
    """The area shrunk by `margin` m (mitred, so still convex with a horizontal lowest edge);
    the area itself if it would vanish."""
    if margin <= 0:
        return area
    shrunk = area.polygon.buffer(-margin, join_style="mitre")
    if shrunk.is_empty or shrunk.geom_type != "Polygon" or shrunk.area <= 0:
        return area
    try:
        return ConvexArea(shrunk)
    except ValueError:
        return area
