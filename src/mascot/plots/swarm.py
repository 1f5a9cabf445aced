"""Drawing helpers every swarm figure shares: agent colours (the leader blue), the covered
area and the target area on a top view, the bandwidth map's extent and the planar limits of a
mission (any `mascot.swarm.trace.SwarmTrace`, as the `TopView` it reads)."""

from __future__ import annotations

from typing import Protocol

import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath
from shapely.geometry.base import BaseGeometry

from mascot.plots.files import TAB10

__all__ = [
    "COVERED_COLOR",
    "LEADER_COLOR",
    "RECOVERY_COLOR",
    "TopView",
    "agent_colors",
    "bandwidth_extent",
    "pairwise_planar_distances",
    "plot_min_distance",
    "recovery_intervals",
    "runs_of",
    "shade_recovery",
]


class TopView(Protocol):
    """What a top view reads of a swarm result (a `mascot.swarm.trace.SwarmTrace`): arrays
    `(time, agent, dim)`, lengths in m."""

    time: np.ndarray
    positions: np.ndarray
    path_xy: np.ndarray
    bandwidth_grid: np.ndarray
    bandwidth_cell_m: float
    aperture_deg: float
    ts_s: float
    r_safe_m: float

    @property
    def n_agents(self) -> int: ...

    @property
    def half_sides(self) -> np.ndarray: ...

    @property
    def area_polygon(self) -> shapely.Polygon: ...

    @property
    def area_bounds(self) -> np.ndarray: ...

    def phase(self, k: int) -> str: ...


LEADER_COLOR = "tab:blue"
COVERED_COLOR = "0.75"
RECOVERY_COLOR = "0.85"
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


def _draw_area(ax: Axes, result: TopView, label: str | None = None) -> None:
    """Outline the target area's polygon (m) on a top view."""
    ax.plot(*result.area_polygon.exterior.xy, color="0.4", linewidth=0.8, label=label, zorder=2)


def bandwidth_extent(result: TopView) -> tuple[float, float, float, float]:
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


def _planar_limits(result: TopView, margin: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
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


def runs_of(mask: np.ndarray) -> list[tuple[int, int]]:
    """Contiguous runs of True in a 1-D bool array, as (start, stop) indices, stop exclusive."""
    padded = np.concatenate(([False], np.asarray(mask, dtype=bool), [False]))
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def recovery_intervals(result: TopView) -> list[tuple[float, float]]:
    """Time intervals (t0, t1) in s during which the swarm was in the recovery state.

    `result.recovery[k]` holds over the step [t_k, t_k+1), so a run of recovery steps k0..k1
    gives the interval (t_k0, t_k1+1).
    """
    return [(float(result.time[a]), float(result.time[b])) for a, b in runs_of(result.recovery)]


def shade_recovery(ax: Axes, result: TopView) -> None:
    """Shade the recovery intervals of a leader-follower result on a time axis, labelled once
    for the legend."""
    for j, (t0, t1) in enumerate(recovery_intervals(result)):
        ax.axvspan(t0, t1, color=RECOVERY_COLOR, zorder=0, label="recovery" if j == 0 else None)


def pairwise_planar_distances(result: TopView) -> np.ndarray:
    """(T+1, N, N) m, planar (x, y) distances between every pair of agents at every sample."""
    xy = result.positions[:, :, :2]
    return np.linalg.norm(xy[:, :, None, :] - xy[:, None, :, :], axis=-1)


def plot_min_distance(result: TopView) -> Figure:
    """Minimum planar distance (m) between any two agents of a leader-follower result vs time,
    against 2 R_safe, recovery intervals shaded."""
    fig = Figure(figsize=(9.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    shade_recovery(ax, result)
    distances = pairwise_planar_distances(result)
    n = result.n_agents
    if n > 1:
        off_diagonal = distances[:, ~np.eye(n, dtype=bool)]
        ax.plot(
            result.time,
            off_diagonal.min(axis=1),
            color="k",
            linewidth=1.2,
            label="min. pairwise distance",
        )
    ax.axhline(
        2 * result.r_safe_m,
        color="tab:red",
        linestyle="--",
        label=f"$2 R_{{safe}}$ = {2 * result.r_safe_m:g} m",
    )
    ax.set(xlabel="time [s]", ylabel="planar distance [m]", xlim=(result.time[0], result.time[-1]))
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Minimum distance between agents" + ("" if n > 1 else " (single agent)"))
    return fig
