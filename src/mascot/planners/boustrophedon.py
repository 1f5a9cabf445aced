"""Boustrophedon (lawnmower) lanes over a polygon: the fixed-footprint coverage path that the
ch. 5 online planner adapts (thesis Sec. 5.3: "a widespread approach to achieve coverage when
the scanned area is constant is to follow a lawnmower path"), and the path of its baseline
(`systems.online_planner.baseline`).

Geometry (all lengths in metres). The footprint is an axis-aligned rectangle of half extents
`end_inset_m` along the lanes (x) and `inset_m` across them (y); a camera footprint is the
square of half side R = z tan(phi/2), Eq. (4.8), and a line-abreast formation's is a taller
rectangle. Lanes run along x at heights y_0 > y_1 > ... from the top down: y_0 = ymax - inset,
then `swath_m` apart, the last one raised to ymin + inset if the step would take it lower (so
it is at most `inset_m` above the bottom; a polygon lower than 2 inset has the one lane y_0).
Each lane is clipped so that the footprint at its ends just reaches the polygon's extreme
points within the lane's band [y - inset, y + inset]: it runs from xmin + end_inset to
xmax - end_inset of (polygon ∩ band), or is the band's midpoint when that is narrower than the
footprint. The lanes are joined end to end in a snake (left to right, right to left, ...) by
straight connecting segments.

Coverage: the footprint swept along lane y covers [xmin, xmax] x [y - inset, y + inset] of its
band, hence all of polygon ∩ band; the bands tile [ymin, ymax] when swath_m <= 2 inset_m. So
the footprints along the lanes alone cover any polygon (convex or not). A lane end lies inside
the polygon when the polygon's edges near it are steeper than inset/end_inset (|dx/dy| <=
end_inset/inset; always for a rectangle); at a shallower edge the footprint has to overhang
the border to reach the corner of the band, so the lane end lies outside by at most
inset |dx/dy| - end_inset. (Clipping lanes to the polygon eroded by the footprint instead
keeps them inside but leaves uncovered slivers between lanes at every such edge.)
"""

from __future__ import annotations

import numpy as np
import shapely

__all__ = ["boustrophedon_lanes", "boustrophedon_path", "lane_heights"]

# Relative tolerance (of the polygon's height) under which a lane counts as already at the
# bottom lane's height: no extra lane a rounding error away from the last one.
_TOL = 1e-9


def lane_heights(ymin: float, ymax: float, *, swath_m: float, inset_m: float) -> np.ndarray:
    """(L,) m, the lanes' heights from the top down (module docstring): ymax - inset, then
    `swath_m` apart, the last raised to ymin + inset; one lane if ymax - ymin <= 2 inset."""
    if not swath_m > 0 or not inset_m > 0:
        raise ValueError(f"swath_m and inset_m must be positive, got {swath_m}, {inset_m}")
    bottom = ymin + inset_m
    tol = _TOL * max(ymax - ymin, 1.0)
    ys = [ymax - inset_m]
    while ys[-1] > bottom + tol:
        ys.append(max(ys[-1] - swath_m, bottom))
    return np.array(ys)


def boustrophedon_lanes(
    polygon: shapely.Polygon,
    *,
    swath_m: float,
    inset_m: float,
    end_inset_m: float | None = None,
) -> np.ndarray:
    """(L, 2, 2) m, each lane's start and end point in flight order, from the top down: lane
    0 left to right, lane 1 right to left, ... (module docstring). `end_inset_m` is the
    footprint's half extent along the lanes (default `inset_m`: a square footprint)."""
    end = inset_m if end_inset_m is None else end_inset_m
    if not end >= 0:
        raise ValueError(f"end_inset_m must be non-negative, got {end}")
    if polygon.is_empty or polygon.area <= 0:
        raise ValueError("the polygon must have a positive area")
    xmin, ymin, xmax, ymax = polygon.bounds
    lanes = []
    for i, y in enumerate(lane_heights(ymin, ymax, swath_m=swath_m, inset_m=inset_m)):
        band = shapely.box(xmin - 1.0, y - inset_m, xmax + 1.0, y + inset_m)
        bx0, _, bx1, _ = polygon.intersection(band).bounds
        x0, x1 = bx0 + end, bx1 - end
        if x0 > x1:  # the band is narrower than the footprint: hover over its middle
            x0 = x1 = 0.5 * (bx0 + bx1)
        lane = np.array([[x0, y], [x1, y]])
        lanes.append(lane if i % 2 == 0 else lane[::-1])
    return np.array(lanes)


def boustrophedon_path(
    polygon: shapely.Polygon,
    *,
    swath_m: float,
    inset_m: float,
    end_inset_m: float | None = None,
) -> np.ndarray:
    """(M, 2) m, the lanes of `boustrophedon_lanes` joined end to end in a snake by straight
    connecting segments (consecutive repeated points dropped: M <= 2 L)."""
    points = boustrophedon_lanes(
        polygon, swath_m=swath_m, inset_m=inset_m, end_inset_m=end_inset_m
    ).reshape(-1, 2)
    keep = np.concatenate([[True], np.any(np.diff(points, axis=0) != 0, axis=1)])
    return points[keep]
