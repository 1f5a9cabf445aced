"""The boustrophedon baseline of the ch. 5 coverage mission (beyond the thesis): the lawnmower
path the online planner adapts (Sec. 5.3: "a widespread approach to achieve coverage when the
scanned area is constant is to follow a lawnmower path"), flown by the same swarm.

Same agents, NMPC, formation costs, safety filter, start (`build.initial_positions`) and
bandwidth field as the online planner (`swarm.leader_follower`); only the leader's reference
and the altitude references differ. So what the comparison measures is the plan, not the
controller.

The leader's reference (`LaneReference`, lengths m, the same step d per sample as Algorithm 1,
the NMPC tracking X_1(t) + k d): straight lanes along x from the top of the area down, each
placed when the previous one ends, from the union shape the leader knows then (its extents
about the leader, scaled to the lane's altitude: the footprints, Eq. (4.8), and the followers'
offsets r (R_i + R_1), Eq. (4.15), grow with z):

- lane 0's union shape has its top on the area's top; lane i + 1's top is `planner.l_thr_pct`
  percent of the union shape's height V above the highest bottom flown in lane i (the overlap
  of Algorithm 1's L_thr, measured on what was flown, not planned); the lane whose union shape,
  at the altitude the band above the lowest edge supports, reaches from that edge to the line
  is the last, its bottom on that edge (none below the area);
- a lane is clipped to the polygon: the leader starts it on the border of the area shrunk by
  `planner.leader_margin_m` (shapely) and ends it where its next step would leave that area;
  in the lane d_y keeps the union shape's edge on the lane's line, with `DEADBAND_M` on the
  side that overlaps more than planned;
- between lanes the reference goes straight to the next lane's start ("turning"), and is
  always projected into the shrunk area.

The altitude (`planner.baseline_altitude`): `"lane"`, each lane's is the highest z that the
least bandwidth over the lane's band supports, H(min b) >= z, Eq. (4.19), the band being the
union shape's height at z (it grows with z: the highest z that fits, searched on a 0.1 m
grid; z_min if none does); `"mean"`, H of the mean bandwidth over the area, everywhere;
`"z_min"`, the lowest allowed, everywhere. The leader's altitude reference is that; the
followers' is the leader's newest broadcast altitude (`FollowLeaderAltitude`). The mission ends
when the leader has reached the last lane's end.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import shapely

from mascot.metrics.coverage_grid import CoverageGrid
from mascot.planners.online_coverage import ConvexArea
from mascot.swarm.altitude import AltitudeMap
from mascot.swarm.sensing import Measurement

__all__ = ["LaneReference", "band_bandwidth", "mean_bandwidth"]

# The leader counts as at a lane's end or a turn's target within this distance of it (its
# NMPC tracks the reference with a lag of a few decimetres at 0.1 m per sample).
REACHED_M = 0.5
# How much more than planned a lane's union shape may overlap before the lane follows it, m
# (a tenth of the L_thr = 20 % overlap of a 30 m union shape).
DEADBAND_M = 0.6
# The candidate lane altitudes of the "lane" policy are z_min, z_min + this, ..., z_max, m
# (the altitude error the metrics tolerate is 0.5 m).
ALTITUDE_STEP_M = 0.1


def band_bandwidth(field, polygon: shapely.Polygon, cell_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The bandwidth over the area's raster cells of side `cell_m`, row by row: ((ny,) m the
    rows' centre heights, (ny,) kbit/s the least bandwidth of each row's cells inside the
    area, inf for a row with none)."""
    grid = CoverageGrid(polygon, cell_m=cell_m)
    xs, ys = grid.cell_centres()
    b = field(*np.meshgrid(xs, ys))
    return ys, np.where(grid.inside, b, np.inf).min(axis=1)


def mean_bandwidth(field, polygon: shapely.Polygon, cell_m: float) -> float:
    """Mean of the bandwidth field (kbit/s) over the centres of the area's raster cells of side
    `cell_m` (those inside the area, as the coverage metric counts them)."""
    grid = CoverageGrid(polygon, cell_m=cell_m)
    xs, ys = grid.cell_centres()
    x, y = np.meshgrid(xs, ys)
    return float(np.mean(field(x[grid.inside], y[grid.inside])))


class LaneReference:
    """`LeaderReference` of the baseline (module docstring); also the leader's
    `AltitudeReference` (its current lane's altitude)."""

    def __init__(
        self,
        area: ConvexArea,
        *,
        rows: tuple[np.ndarray, np.ndarray],
        altitude: AltitudeMap,
        policy: Literal["lane", "mean", "z_min"],
        b_mean_kbps: float,
        tan_half: float,
        step: tuple[float, float],
        l_thr_pct: float,
        n_p: int,
        leader_margin_m: float,
    ) -> None:
        self.area = area
        self.inner = ConvexArea(area.polygon.buffer(-leader_margin_m, join_style="mitre"))
        self.rows_y, self.rows_b = rows
        self.map = altitude
        self.policy = policy
        self.z_fixed = altitude(b_mean_kbps) if policy == "mean" else altitude.z_min
        span = altitude.z_max - altitude.z_min
        self.candidates = altitude.z_min + np.linspace(
            0.0, span, max(2, math.ceil(span / ALTITUDE_STEP_M) + 1)
        )
        self.tan_half = tan_half
        self.step = np.asarray(step, dtype=float)
        self.overlap = l_thr_pct / 100.0
        self.k = np.arange(1, n_p + 1)[:, None]

    def reset(self) -> None:
        # (target edge y, x of the leader's start, altitude z), in flight order: the union
        # shape's top on the edge in every lane but the last, its bottom in the last.
        self.lanes: list[tuple[float, float, float]] = []
        self._turning = True  # toward the current lane's start
        self._last = False  # the current lane is the last
        self._done = False
        self._point = np.zeros(2)
        self._bottom = -math.inf  # the highest union-shape bottom flown in the current lane

    @property
    def direction(self) -> int:
        """+1 while flying a lane left to right (lanes 0, 2, ...), -1 right to left."""
        return 1 - 2 * ((len(self.lanes) - 1) % 2)

    def _z_for(self, edge: float, per_m: float, *, above: bool) -> float:
        """The lane altitude of the policy, m. For "lane": the highest candidate z with
        H(min b) >= z over the band of height per_m z (the union shape's height per metre of
        altitude) below `edge`, or above it (`above`, the last lane on the lowest edge)."""
        if self.policy != "lane":
            return self.z_fixed
        z = self.candidates
        low, high = (edge, edge + per_m * z) if above else (edge - per_m * z, edge)
        low, high = np.broadcast_arrays(low, high)
        rows = (self.rows_y >= low[:, None]) & (self.rows_y <= high[:, None])
        b = np.where(rows, self.rows_b, np.inf).min(axis=1)
        fits = self.map.over(np.where(np.isfinite(b), b, self.map.b_max)) >= z - 1e-9
        return float(z[fits].max()) if fits.any() else self.map.z_min

    @staticmethod
    def _edges(swarm: np.ndarray, half: np.ndarray) -> tuple[float, float]:
        """The union shape's bottom and top, m."""
        return float(np.min(swarm[:, 1] - half)), float(np.max(swarm[:, 1] + half))

    def _next_lane(self, swarm: np.ndarray, half: np.ndarray) -> None:
        """Place the next lane from the union shape (module docstring)."""
        low, high = self._edges(swarm, half)
        height = high - low
        now = max(float(swarm[0, 2]), 1e-9)
        per_m = height / now  # the union shape's height per metre of altitude
        if self.lanes:  # overlap the lane flown by L_thr of its union shape's height
            top = max(self._bottom, self.area.y_bottom) + self.overlap * height
        else:
            top = self.area.y_top
        # The last lane: on the lowest edge, at an altitude whose union shape reaches the
        # line (the band [y_bottom, top] is the same from either end, so a lane that would
        # reach the floor from the line is always one).
        need = (top - self.area.y_bottom) / per_m
        z_floor = self._z_for(self.area.y_bottom, per_m, above=True)
        self._last = z_floor >= need
        z = z_floor if self._last else min(self._z_for(top, per_m, above=False), need)
        edge = self.area.y_bottom if self._last else top
        # The leader's start: at the side, where the union shape's edge will be on its line.
        y = (edge + (swarm[0, 1] - low) * z / now if self._last
             else edge - (high - swarm[0, 1]) * z / now)  # fmt: skip
        y = float(np.clip(y, self.inner.y_bottom, self.inner.y_top))
        (i_l, _), (i_r, _) = self.inner.crossing(y)
        self.lanes.append((edge, i_l if len(self.lanes) % 2 == 0 else i_r, z))
        self._start_y = y
        self._bottom = -math.inf
        self._turning = True

    def _lane_over(self, swarm: np.ndarray) -> bool:
        """The leader's next reference would leave the area shrunk by the leader's margin."""
        (i_l, _), (i_r, _) = self.inner.crossing(float(swarm[0, 1]))
        if self.direction > 0:
            return swarm[0, 0] + self.step[0] > i_r
        return swarm[0, 0] - self.step[0] < i_l

    def _in_lane(self, swarm: np.ndarray, half: np.ndarray) -> np.ndarray:
        """The step along the lane: dx_max in its direction, and d_y that brings the union
        shape's edge onto the lane's line (its bottom in the last lane, its top before). On
        the side where the edge overlaps more than planned (the top above the line, the
        bottom below the lowest edge) it moves only beyond `DEADBAND_M`: the followers'
        motion moves the edge, and a lane that chased it would zigzag."""
        edge = self.lanes[-1][0]
        low, high = self._edges(swarm, half)
        gap = edge - (low if self._last else high)  # > 0: below the line
        safe = gap < 0 if not self._last else gap > 0  # overlapping more than planned
        if safe:
            gap = float(np.sign(gap)) * max(abs(gap) - DEADBAND_M, 0.0)
        dy = float(np.clip(gap, -self.step[1], self.step[1]))
        return np.array([self.direction * self.step[0], dy])

    # ------------------------------------------------------ the LeaderReference
    def horizon(self, k: int, swarm: np.ndarray, recovery: bool) -> np.ndarray:
        leader, half = swarm[0, :2], swarm[:, 2] * self.tan_half
        if not self.lanes:
            self._next_lane(swarm, half)
        d = np.zeros(2)
        if not recovery and not self._done:
            if self._turning:
                gap = np.array([self.lanes[-1][1], self._start_y]) - leader
                self._turning = bool(np.hypot(*gap) > REACHED_M)
                d = np.clip(gap, -self.step, self.step)
            if not self._turning:
                self._bottom = max(self._bottom, self._edges(swarm, half)[0])
                if not self._lane_over(swarm):
                    d = self._in_lane(swarm, half)
                elif self._last:
                    self._done = True
                    d = np.zeros(2)
                else:
                    self._next_lane(swarm, half)
                    gap = np.array([self.lanes[-1][1], self._start_y]) - leader
                    d = np.clip(gap, -self.step, self.step)
        target = leader + d  # kept in the area shrunk by the leader's margin
        if not self.inner.contains(*target):
            ring = self.inner.polygon.exterior
            q = ring.interpolate(ring.project(shapely.Point(target)))
            d = np.clip(np.array([q.x, q.y]) - leader, -self.step, self.step)
        ref = leader + self.k * d
        self._point = ref[0]
        return ref

    def advance(self, recovery: bool) -> dict:
        return {
            "path_point": self._point,
            "planner_p": math.nan,
            "turning": self._turning,
            "done": self._done,
        }

    def __call__(self, measurement: Measurement, leader: np.ndarray) -> float:
        """The leader's altitude reference: the current lane's, from the moment it is placed
        (the swarm climbs or descends to it on the way there)."""
        return self.lanes[-1][2]
