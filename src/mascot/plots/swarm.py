"""Drawing helpers every swarm figure shares: agent colours (the leader blue), the covered
area and the target area on a top view, the bandwidth map's extent and the planar limits of a
mission (any `SwarmTrace`)."""

from __future__ import annotations

import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath
from shapely.geometry.base import BaseGeometry

from mascot.plots.files import TAB10
from mascot.runtime.trace import SwarmTrace

__all__ = ["COVERED_COLOR", "LEADER_COLOR", "agent_colors", "bandwidth_extent"]


LEADER_COLOR = "tab:blue"
COVERED_COLOR = "0.75"
_FOLLOWER_COLORS = TAB10[1:]


def agent_colors(n_agents: int) -> list[str]:
    """Colour of each agent: the leader (agent 0) blue, followers cycling through tab10."""
    followers = [_FOLLOWER_COLORS[i % len(_FOLLOWER_COLORS)] for i in range(n_agents - 1)]
    return [LEADER_COLOR, *followers]


def _polygons(geometry: BaseGeometry | None) -> list[shapely.Polygon]:
    """The non-empty polygons of a Polygon, MultiPolygon or GeometryCollection (or none)."""
    if geometry is None or geometry.is_empty:
        return []
    parts = shapely.get_parts(geometry)
    return [p for p in parts if isinstance(p, shapely.Polygon) and not p.is_empty]


def _polygon_path(polygon: shapely.Polygon) -> MplPath:
    """Compound path of a polygon with its holes (exterior CCW, holes CW, nonzero fill rule)."""
    polygon = shapely.orient_polygons(polygon)
    rings = [polygon.exterior, *polygon.interiors]
    return MplPath.make_compound_path(
        *[MplPath(np.asarray(r.coords)[:, :2], closed=True) for r in rings]
    )


def _draw_covered_2d(
    ax: Axes, covered: BaseGeometry | None, alpha: float, color: str = COVERED_COLOR
) -> None:
    """Fill the covered area (holes left open) on a top view."""
    for j, polygon in enumerate(_polygons(covered)):
        patch = PathPatch(
            _polygon_path(polygon),
            facecolor=color,
            edgecolor="0.25",
            linewidth=0.8,
            alpha=alpha,
            zorder=1,
            label="covered area" if j == 0 else None,
        )
        ax.add_patch(patch)


def _draw_area(ax: Axes, result: SwarmTrace, label: str | None = None) -> None:
    """Outline the target area's polygon (m) on a top view."""
    ax.plot(*result.area_polygon.exterior.xy, color="0.4", linewidth=0.8, label=label, zorder=2)


def bandwidth_extent(result: SwarmTrace) -> tuple[float, float, float, float]:
    """imshow extent (left, right, bottom, top) in m putting the pixel centres of
    `bandwidth_grid` on its nodes: `bandwidth_cell_m` apart from the area's (xmin, ymin), the
    last ones possibly beyond xmax, ymax. A trace written before `bandwidth_cell_m` existed
    (nan) is drawn as before, its last nodes on xmax, ymax."""
    xmin, ymin, xmax, ymax = result.area_bounds
    ny, nx = result.bandwidth_grid.shape
    cell = float(result.bandwidth_cell_m)
    if not np.isfinite(cell):  # the old assumption, each axis spaced on its own
        hx = (xmax - xmin) / (2 * max(nx - 1, 1))
        hy = (ymax - ymin) / (2 * max(ny - 1, 1))
        return (float(xmin - hx), float(xmax + hx), float(ymin - hy), float(ymax + hy))
    h = cell / 2
    return (
        float(xmin - h),
        float(xmin + (nx - 1) * cell + h),
        float(ymin - h),
        float(ymin + (ny - 1) * cell + h),
    )


def _planar_limits(result: SwarmTrace, margin: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """(xlim, ylim) in m enclosing the target area, the path and every footprint, plus a margin."""
    x, y, r = result.positions[:, :, 0], result.positions[:, :, 1], result.half_sides
    xmin, ymin, xmax, ymax = result.area_bounds
    lo = np.array(
        [
            min(xmin, (x - r).min(), result.path_xy[:, 0].min()),
            min(ymin, (y - r).min(), result.path_xy[:, 1].min()),
        ]
    )
    hi = np.array(
        [
            max(xmax, (x + r).max(), result.path_xy[:, 0].max()),
            max(ymax, (y + r).max(), result.path_xy[:, 1].max()),
        ]
    )
    pad = margin * (hi - lo).max()
    return np.array([lo[0] - pad, hi[0] + pad]), np.array([lo[1] - pad, hi[1] + pad])
