"""Leader reference trajectories of thesis ch. 6 (Sec. 6.6.3), functions of time in 3D.

- experiments A and B: a lawnmower over the area (a polygon), flown at constant speed and
  altitude;
- experiment C: a figure-eight (a lemniscate of Gerono) with a vertical oscillation, timed so
  its peak planar speed is the given one (1 m/s, against the 0.7 m/s of the lawnmower).

The thesis names the shapes only; their sizes are scenario keys (docs/scenarios.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import shapely

from mascot.planners.paths import ArcLengthPath, road_path

__all__ = ["FigureEight", "PathAtSpeed", "Trajectory", "lawnmower_lanes", "lawnmower_path"]


class Trajectory(Protocol):
    """A reference p(t) (3,) m for t in [0, duration_s] (held at its end after that)."""

    @property
    def duration_s(self) -> float: ...

    def positions(self, t: np.ndarray) -> np.ndarray:
        """Reference positions (len(t), 3) m at times t, s."""
        ...


def lawnmower_lanes(vertices: np.ndarray, *, lane_spacing: float, margin: float) -> np.ndarray:
    """(L, 3) m: y, x_from, x_to of each lane of a lawnmower over the polygon `vertices` (V, 2),
    in flying order (the first lane left to right, then alternating).

    The lanes lie at y = ymin + margin, then every lane_spacing while y <= ymax - margin
    (ymin, ymax of the polygon's bounding box). Each lane is the horizontal chord, at its y, of
    the polygon shrunk by `margin` above and below: the points whose vertical segment of
    half-length `margin` lies in the polygon (for the rectangle [0, w] x [0, h]: x over [0, w],
    so the lanes reach the left and right edges). If no y fits (ymax - ymin < 2 margin), one
    lane crosses the polygon itself at mid-height.

    Raises ValueError (the caller names the key) if a lane is empty or splits into pieces.
    """
    v = np.asarray(vertices, dtype=float)
    heights, half = _lane_heights(v, lane_spacing, margin)
    lanes = []
    for i, y in enumerate(heights):
        pieces = _shrunk_chord(v, float(y), half, _tolerance(v))
        if not pieces:
            raise ValueError(
                f"the lawnmower lane at y = {y:g} m has no length inside the area shrunk by "
                f"path.margin_m = {margin:g} m above and below it (lanes from y = "
                f"{heights[0]:g} m every path.lane_spacing_m = {lane_spacing:g} m); use a "
                "larger area, or another path.lane_spacing_m or path.margin_m"
            )
        if len(pieces) > 1:
            raise ValueError(
                f"the lawnmower lane at y = {y:g} m crosses the area (shrunk by path.margin_m "
                f"= {margin:g} m above and below it) in {len(pieces)} pieces, "
                f"x in {', '.join(f'[{a:.3g}, {b:.3g}]' for a, b in pieces)} m; a lane must be "
                "one chord: use another polygon, path.lane_spacing_m or path.margin_m"
            )
        a, b = pieces[0]
        lanes.append((y, a, b) if i % 2 == 0 else (y, b, a))
    return np.array(lanes, dtype=float)


def _lane_heights(v: np.ndarray, lane_spacing: float, margin: float) -> tuple[np.ndarray, float]:
    """The lanes' y, m, and the half-height of the shrinking (0 for the one mid-height lane)."""
    ymin, ymax = float(v[:, 1].min()), float(v[:, 1].max())
    heights = np.arange(ymin + margin, ymax - margin + 1e-9, lane_spacing)
    if len(heights) == 0:
        return np.array([ymin + (ymax - ymin) / 2]), 0.0
    return heights, margin


def _tolerance(v: np.ndarray) -> float:
    """Rounding tolerance, m, of the geometry of the polygon v (V, 2)."""
    return 1e-9 * max(1.0, float(np.ptp(v, axis=0).max()))


def _shrunk_chord(v: np.ndarray, y: float, half: float, tol: float) -> list[tuple[float, float]]:
    """The x intervals (longer than tol) of the points (x, y) whose vertical segment
    [y - half, y + half] lies in the closed polygon v (V, 2)."""
    a, b = v, np.roll(v, -1, axis=0)  # the edges a -> b
    # The closed chord at y: the interior crossings (half-open rule), paired in x order, and
    # the horizontal edges on the line.
    up = (a[:, 1] <= y) & (y < b[:, 1])
    down = (b[:, 1] <= y) & (y < a[:, 1])
    cross = up | down
    ya, yb = a[cross, 1], b[cross, 1]
    xs = np.sort(a[cross, 0] + (y - ya) * (b[cross, 0] - a[cross, 0]) / (yb - ya))
    chord = [(float(xs[k]), float(xs[k + 1])) for k in range(0, len(xs) - 1, 2)]
    flat = (a[:, 1] == y) & (b[:, 1] == y)
    chord += [
        (float(min(p, q)), float(max(p, q))) for p, q in zip(a[flat, 0], b[flat, 0], strict=True)
    ]
    chord = _merge(chord)
    # Where the boundary passes through the strip y - half <= y' <= y + half, the vertical
    # segment leaves the polygon (or runs along its boundary, a set of zero length); an edge
    # that meets the strip over less than tol in y only touches its border (rounding).
    lo, hi = y - half, y + half
    bad = []
    if half > tol:
        for (x1, y1), (x2, y2) in zip(a, b, strict=True):
            if y1 == y2:
                if lo + tol < y1 < hi - tol:
                    bad.append((min(x1, x2), max(x1, x2)))
                continue
            if min(hi, max(y1, y2)) - max(lo, min(y1, y2)) <= tol:
                continue
            t0, t1 = sorted(((lo - y1) / (y2 - y1), (hi - y1) / (y2 - y1)))
            t0, t1 = max(t0, 0.0), min(t1, 1.0)
            p, q = x1 + t0 * (x2 - x1), x1 + t1 * (x2 - x1)
            bad.append((min(p, q), max(p, q)))
    for c, d in _merge(bad):
        chord = [piece for x0, x1 in chord for piece in ((x0, min(x1, c)), (max(x0, d), x1))]
    return [(x0, x1) for x0, x1 in chord if x1 - x0 > tol]


def _merge(intervals: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The union of closed intervals, as sorted disjoint ones."""
    out: list[tuple[float, float]] = []
    for x0, x1 in sorted(intervals):
        if out and x0 <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], x1))
        else:
            out.append((x0, x1))
    return out


def lawnmower_path(
    *, vertices: np.ndarray, lane_spacing: float, margin: float, corner_radius: float
) -> ArcLengthPath:
    """The lanes of `lawnmower_lanes` over the polygon `vertices` (V, 2) m, joined by straight
    lane changes, all corners rounded by `corner_radius`.

    Raises ValueError (the caller names the key) as `lawnmower_lanes` does, or if a lane change
    or a rounded corner leaves the shrunk polygon (possible only if it is not convex).
    """
    lanes = lawnmower_lanes(vertices, lane_spacing=lane_spacing, margin=margin)
    waypoints = []
    for y, x_from, x_to in lanes:
        waypoints += [(x_from, y), (x_to, y)]
    path = road_path(waypoints=np.array(waypoints), corner_radius=corner_radius)
    v = np.asarray(vertices, dtype=float)
    outside = _outside(v, path.xy, _lane_heights(v, lane_spacing, margin)[1])
    if outside is not None:
        raise ValueError(
            f"the lawnmower leaves the area shrunk by path.margin_m = {margin:g} m above and "
            f"below it at ({outside[0]:.3g}, {outside[1]:.3g}) m, on a lane change (the area "
            "is not convex there): use another polygon, path.lane_spacing_m or path.margin_m"
        )
    return path


def _outside(v: np.ndarray, xy: np.ndarray, half: float) -> np.ndarray | None:
    """The first point of xy (M, 2) whose vertical segment of half-length `half` leaves the
    polygon v (V, 2) by more than a rounding tolerance, or None."""
    tol = _tolerance(v)
    polygon = shapely.Polygon(v).buffer(2 * tol)
    h = half - tol
    if h > 0:
        ends = np.stack([xy - [0.0, h], xy + [0.0, h]], axis=1)  # (M, 2, 2)
        probes = shapely.linestrings(ends)
    else:
        probes = shapely.points(xy)
    inside = shapely.covers(polygon, probes)
    return None if inside.all() else xy[np.argmin(inside)]


@dataclass(frozen=True)
class PathAtSpeed:
    """A planar path flown at `speed` m/s and constant `altitude` m."""

    path: ArcLengthPath
    speed: float
    altitude: float

    @property
    def duration_s(self) -> float:
        return self.path.length / self.speed

    def positions(self, t: np.ndarray) -> np.ndarray:
        xy = self.path.point(self.speed * np.asarray(t, dtype=float))
        return np.column_stack([xy, np.full(len(xy), self.altitude)])


@dataclass(frozen=True)
class FigureEight:
    """x = c_x + a sin(w t), y = c_y + a/2 sin(2 w t), z = z_0 + a_z sin(w t), with
    w = speed / (a sqrt(2)) so the planar speed peaks (at the crossing) at `speed`."""

    centre: tuple[float, float]
    half_width: float
    altitude: float
    z_amplitude: float
    laps: float
    speed: float

    @property
    def omega(self) -> float:
        return self.speed / (self.half_width * np.sqrt(2.0))

    @property
    def duration_s(self) -> float:
        return 2.0 * np.pi * self.laps / self.omega

    def positions(self, t: np.ndarray) -> np.ndarray:
        th = self.omega * np.clip(np.asarray(t, dtype=float), 0.0, self.duration_s)
        a = self.half_width
        return np.column_stack(
            [
                self.centre[0] + a * np.sin(th),
                self.centre[1] + 0.5 * a * np.sin(2.0 * th),
                self.altitude + self.z_amplitude * np.sin(th),
            ]
        )
