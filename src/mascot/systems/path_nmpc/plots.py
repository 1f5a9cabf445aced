"""Figures of a ch. 4 mission (thesis Figs. 4.6.1-4.6.8).

Every function takes a `LeaderFollowerResult` and returns a `matplotlib.figure.Figure` built without
pyplot, so nothing here depends on a display, a backend or global figure state.
Agent 0 is the leader and is drawn in blue and thicker.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from shapely.geometry.base import BaseGeometry

from mascot.plots.files import save_figures
from mascot.plots.swarm import (
    COVERED_COLOR,
    LEADER_COLOR,
    _draw_area,
    _draw_covered_2d,
    _planar_limits,
    _polygons,
    agent_colors,
    bandwidth_extent,
    pairwise_planar_distances,
    plot_min_distance,
    runs_of,
    shade_recovery,
)
from mascot.swarm.leader_follower.result import LeaderFollowerResult

__all__ = [
    "plot_altitude_error",
    "plot_coverage_2d",
    "plot_fov_snapshots",
    "plot_trajectories_3d",
    "plot_xy_coordinates",
    "save_swarm_plots",
]

LEADER_PROJECTION_COLOR = "lightskyblue"


def _agent_label(i: int) -> str:
    return "leader (0)" if i == 0 else f"agent {i}"


def _initial_position_handle() -> Line2D:
    """Legend entry of the round markers at the agents' initial positions."""
    return Line2D(
        [], [], color="0.3", marker="o", linestyle="", markeredgecolor="k", label="initial position"
    )


def _line_width(i: int) -> float:
    return 2.4 if i == 0 else 1.3


def _ground_triangles(covered: BaseGeometry | None) -> list[np.ndarray]:
    """Triangles (3, 3) m tiling the covered area on the plane z = 0, holes excluded."""
    triangles = []
    for polygon in _polygons(covered):
        tiles = shapely.get_parts(shapely.constrained_delaunay_triangles(polygon))
        for tile in tiles:
            xy = np.asarray(tile.exterior.coords)[:3, :2]
            triangles.append(np.column_stack([xy, np.zeros(3)]))
    return triangles


def plot_trajectories_3d(
    result: LeaderFollowerResult, covered: BaseGeometry | None = None
) -> Figure:
    """3-D trajectories with the path, the leader's ground projection and the covered area.

    Like Figs. 4.6.1-4.6.5: trajectories in m, initial positions as round markers, the reference
    path (black dashed) and the leader's projection (light blue) on z = 0, and `covered` (a
    shapely (Multi)Polygon in m, optional) filled in gray on z = 0.
    """
    fig = Figure(figsize=(9.0, 7.0), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    colors = agent_colors(result.n_agents)
    pos = result.positions

    ax.computed_zorder = False  # the ground plane z = 0 is drawn first, the flight above it
    triangles = _ground_triangles(covered)
    if triangles:
        face = to_rgba(COVERED_COLOR)
        ground = Poly3DCollection(triangles, facecolors=face, edgecolors=face, linewidths=0.3)
        ax.add_collection3d(ground)
    ax.plot(*result.path_xy.T, 0.0, color="k", linestyle="--", linewidth=1.2, zorder=2.5)
    ax.plot(pos[:, 0, 0], pos[:, 0, 1], 0.0, color=LEADER_PROJECTION_COLOR, linewidth=3.5, zorder=2)
    for i in range(result.n_agents):
        ax.plot(
            *pos[:, i].T, color=colors[i], linewidth=_line_width(i), label=_agent_label(i), zorder=3
        )
        ax.scatter(*pos[0, i], color=colors[i], s=36, edgecolors="k", depthshade=False, zorder=4)

    xlim, ylim = _planar_limits(result)
    z_top = 1.1 * pos[:, :, 2].max()
    ax.set(xlim=xlim, ylim=ylim, zlim=(0.0, z_top))
    span = max(np.ptp(xlim), np.ptp(ylim))
    ax.set_box_aspect((np.ptp(xlim), np.ptp(ylim), 0.45 * span))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=28.0, azim=-60.0)
    handles, _ = ax.get_legend_handles_labels()
    handles += [
        _initial_position_handle(),
        Line2D([], [], color="k", linestyle="--", label="reference path"),
        Line2D(
            [], [], color=LEADER_PROJECTION_COLOR, linewidth=3.5, label="leader projection on z = 0"
        ),
    ]
    if triangles:
        handles.append(Patch(facecolor=COVERED_COLOR, label="covered area"))
    ax.legend(handles=handles, loc="upper left", fontsize=8, ncols=2)
    ax.set_title(f"Trajectories and covered area, N = {result.n_agents}")
    return fig


def _plot_planar_trajectories(ax: Axes, result: LeaderFollowerResult) -> None:
    """Draw the agents' (x, y) trajectories with round markers at their initial positions."""
    colors = agent_colors(result.n_agents)
    pos = result.positions
    for i in range(result.n_agents):
        ax.plot(
            pos[:, i, 0],
            pos[:, i, 1],
            color=colors[i],
            linewidth=_line_width(i),
            label=_agent_label(i),
            zorder=3,
        )
        ax.plot(pos[0, i, 0], pos[0, i, 1], "o", color=colors[i], markeredgecolor="k", zorder=4)


def plot_coverage_2d(result: LeaderFollowerResult, covered: BaseGeometry | None = None) -> Figure:
    """Top view: bandwidth map (kbit/s), covered area (gray), target area (outline), path
    (dashed) and trajectories."""
    fig = Figure(figsize=(9.0, 6.5), layout="constrained")
    ax = fig.add_subplot()
    image = ax.imshow(
        result.bandwidth_grid,
        origin="lower",
        extent=bandwidth_extent(result),
        cmap="viridis",
        interpolation="nearest",
        zorder=0,
    )
    fig.colorbar(image, ax=ax, label="available bandwidth [kbit/s]", shrink=0.85)
    _draw_covered_2d(ax, covered, alpha=0.45)
    _draw_area(ax, result, label="target area")
    _plot_planar_trajectories(ax, result)
    ax.plot(
        *result.path_xy.T,
        color="k",
        linestyle="--",
        linewidth=1.2,
        label="reference path",
        zorder=5,
    )
    xlim, ylim = _planar_limits(result)
    ax.set(xlim=xlim, ylim=ylim, aspect="equal", xlabel="x [m]", ylabel="y [m]")
    handles, _ = ax.get_legend_handles_labels()
    handles.append(_initial_position_handle())
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.1), ncols=5, fontsize=8)
    ax.set_title(f"Covered area over the bandwidth map, N = {result.n_agents}")
    return fig


def plot_altitude_error(result: LeaderFollowerResult) -> Figure:
    """Altitude tracking error z_i - z_ref_i (m) vs time (Fig. 4.6.6), and z_i with z_ref_i."""
    fig = Figure(figsize=(9.0, 6.5), layout="constrained")
    ax_err, ax_z = fig.subplots(2, 1, sharex=True)
    colors = agent_colors(result.n_agents)
    z = result.positions[:, :, 2]
    for ax in (ax_err, ax_z):
        shade_recovery(ax, result)
    for i in range(result.n_agents):
        ax_err.plot(
            result.time,
            z[:, i] - result.z_ref[:, i],
            color=colors[i],
            linewidth=_line_width(i) * 0.7,
            label=_agent_label(i),
        )
        ax_z.plot(result.time, z[:, i], color=colors[i], linewidth=_line_width(i) * 0.7)
        ax_z.plot(result.time, result.z_ref[:, i], color=colors[i], linestyle="--", linewidth=0.9)
    ax_err.axhline(0.0, color="k", linewidth=0.6, zorder=1.5)
    ax_err.set(ylabel="$z_i - z_{ref,i}$ [m]", title="Altitude tracking error")
    handles, _ = ax_err.get_legend_handles_labels()
    handles += [
        Line2D([], [], color="k", label="altitude $z_i$"),
        Line2D([], [], color="k", linestyle="--", label="reference $z_{ref,i}$"),
    ]
    fig.legend(handles=handles, loc="outside right upper", fontsize=8)
    ax_z.set(
        xlabel="time [s]",
        ylabel="altitude [m]",
        xlim=(result.time[0], result.time[-1]),
        title="Altitude and reference altitude, Eq. (4.19)",
    )
    for ax in (ax_err, ax_z):
        ax.grid(alpha=0.3)
    return fig


def plot_xy_coordinates(result: LeaderFollowerResult) -> Figure:
    """x_i(t) and y_i(t) in m of all agents, recovery intervals shaded gray (Fig. 4.6.7)."""
    fig = Figure(figsize=(9.0, 6.5), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    colors = agent_colors(result.n_agents)
    for dim, (ax, name) in enumerate(zip(axes, ("x", "y"), strict=True)):
        shade_recovery(ax, result)
        for i in range(result.n_agents):
            ax.plot(
                result.time,
                result.positions[:, i, dim],
                color=colors[i],
                linewidth=_line_width(i) * 0.7,
                label=_agent_label(i),
            )
        ax.set_ylabel(f"{name} [m]")
        ax.grid(alpha=0.3)
    axes[0].set_title("Agents' coordinates in the tracking and recovery states")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside right upper", fontsize=8)
    axes[1].set(xlabel="time [s]", xlim=(result.time[0], result.time[-1]))
    return fig


def _snapshot_samples(result: LeaderFollowerResult) -> tuple[int, int | None]:
    """Sample indices (tracking, recovery) for the FoV snapshot figure.

    Tracking: the midpoint of the longest tracking run (the latest of equally long ones, to stay
    clear of the initial transient); sample 0 if the swarm never tracked.
    Recovery: within the longest recovery run, the sample where the swarm is most spread
    (largest planar distance between two agents); None if the swarm never recovered.
    """
    tracking_runs = runs_of(~np.asarray(result.recovery, dtype=bool))
    start, stop = max(tracking_runs, key=lambda run: (run[1] - run[0], run[0]), default=(0, 1))
    tracking = (start + stop - 1) // 2
    recovery_runs = runs_of(result.recovery)
    if not recovery_runs:
        return tracking, None
    start, stop = max(recovery_runs, key=lambda run: run[1] - run[0])
    spread = pairwise_planar_distances(result)[start:stop].max(axis=(1, 2))
    return tracking, start + int(np.argmax(spread))


def _draw_footprints(ax: Axes, result: LeaderFollowerResult, k: int, linestyle: str) -> None:
    """Draw the square FoV of every agent at sample k, with a dot at each centre."""
    colors = agent_colors(result.n_agents)
    for i in range(result.n_agents):
        x, y, _ = result.positions[k, i]
        r = result.half_sides[k, i]
        square = Rectangle(
            (x - r, y - r),
            2 * r,
            2 * r,
            fill=False,
            edgecolor=colors[i],
            linestyle=linestyle,
            linewidth=_line_width(i) * 0.8,
        )
        ax.add_patch(square)
        ax.plot(x, y, "o", color=colors[i], markersize=3)


def _footprint_view(
    result: LeaderFollowerResult, samples: list[int]
) -> tuple[np.ndarray, np.ndarray]:
    """(xlim, ylim) in m enclosing every footprint at the given samples, plus an 8 % margin."""
    centres = result.positions[samples, :, :2].reshape(-1, 2)
    half = result.half_sides[samples].reshape(-1, 1)
    lo, hi = (centres - half).min(axis=0), (centres + half).max(axis=0)
    pad = 0.08 * (hi - lo).max()
    return np.array([lo[0] - pad, hi[0] + pad]), np.array([lo[1] - pad, hi[1] + pad])


def plot_fov_snapshots(result: LeaderFollowerResult) -> Figure:
    """FoV squares (m) at a tracking instant (solid) and a recovery instant (dashed), Fig. 4.6.8."""
    tracking, recovery = _snapshot_samples(result)
    samples = [tracking] if recovery is None else [tracking, recovery]
    xlim, ylim = _footprint_view(result, samples)
    height = float(np.clip(6.5 * np.ptp(ylim) / np.ptp(xlim) + 1.0, 4.0, 9.0))
    fig = Figure(figsize=(8.0, height), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(*result.path_xy.T, color="k", linestyle="--", linewidth=1.2)
    handles = [
        Line2D([], [], color="k", linestyle="--", label="reference path"),
        Patch(fill=False, edgecolor=LEADER_COLOR, linewidth=2, label="leader"),
    ]
    for k, linestyle, state in zip(samples, ("-", "--"), ("tracking", "recovery"), strict=False):
        _draw_footprints(ax, result, k, linestyle)
        handles.append(
            Line2D(
                [],
                [],
                color="0.3",
                linestyle=linestyle,
                label=f"{state}, t = {result.time[k]:.1f} s",
            )
        )
    ax.set(xlim=xlim, ylim=ylim, aspect="equal", xlabel="x [m]", ylabel="y [m]")
    ax.legend(handles=handles, loc="best", fontsize=8)
    title = "Areas scanned in the tracking (solid) and recovery (dashed) states"
    if recovery is None:
        title = "Areas scanned in the tracking state (the swarm never entered recovery)"
    ax.set_title(title)
    return fig


def save_swarm_plots(
    result: LeaderFollowerResult, out_dir: str | Path, covered: BaseGeometry | None = None
) -> list[Path]:
    """Write the six swarm figures as PNGs (dpi 130) into `out_dir`; return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    builders = {
        "trajectories_3d.png": lambda: plot_trajectories_3d(result, covered),
        "coverage_2d.png": lambda: plot_coverage_2d(result, covered),
        "altitude_error.png": lambda: plot_altitude_error(result),
        "xy_coordinates.png": lambda: plot_xy_coordinates(result),
        "fov_snapshots.png": lambda: plot_fov_snapshots(result),
        "min_distance.png": lambda: plot_min_distance(result),
    }
    return save_figures(builders, out)
