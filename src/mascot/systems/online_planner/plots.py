"""Figures of a ch. 5 mission (thesis Figs. 5.4.1-5.4.5, 5.6.1-5.6.5).

Every function takes a `CoverageResult` (and, for the coverage figures, the `CoverageGrid` of
its flown footprints, `metrics.coverage_grid`) and returns a `matplotlib.figure.Figure` built
without pyplot. Agent 0 is the leader, drawn in blue and thicker; the planned path (the
planner's reference point at every sample) is dashed orange, as in the thesis.

The covered area is drawn from the raster (one image, whatever the mission's length) and the
trails are thinned to a few thousand points: for a 10,000-step, 10-agent mission the five
figures take about 1.7 s of CPU to build and save, plus 0.6 s for the raster (pass it to
`save_coverage_plots` when it is at hand).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon, Rectangle

from mascot.metrics.coverage_grid import CoverageGrid
from mascot.plots.files import save_figures
from mascot.plots.swarm import (
    LEADER_COLOR,
    _planar_limits,
    agent_colors,
    bandwidth_extent,
    plot_min_distance,
    runs_of,
    shade_recovery,
)
from mascot.systems.online_planner.metrics import coverage_grid
from mascot.systems.online_planner.result import CoverageResult

__all__ = [
    "PLANNED_PATH_COLOR",
    "plot_altitude_tracking",
    "plot_coverage_map",
    "plot_coverage_time",
    "plot_planner",
    "save_coverage_plots",
    "snapshot_samples",
    "turning_intervals",
    "union_height",
]

PLANNED_PATH_COLOR = "darkorange"
COVERED_AREA_COLOR = "lightskyblue"  # the covered raster (light blue, as in Figs. 5.4.1-5.4.3)
TURNING_COLOR = "tab:orange"
BAND_COLOR = "tab:green"
N_SNAPSHOTS = 5  # FoV snapshots on the coverage map (Figs. 5.6.4-5.6.5)
_TRAIL_POINTS = 3000  # each trail is thinned to at most this many points


def _label(i: int) -> str:
    return "leader (0)" if i == 0 else f"agent {i}"


def _thin(n: int, points: int = _TRAIL_POINTS) -> np.ndarray:
    """Indices of at most `points` samples of 0..n-1, evenly spread, first and last kept."""
    return np.unique(np.linspace(0, n - 1, min(n, points)).round().astype(int))


def turning_intervals(result: CoverageResult) -> list[tuple[float, float]]:
    """Time intervals (t0, t1) s of the planner's turning manoeuvres (`turning[k]` holds over
    the step [t_k, t_k+1))."""
    return [(float(result.time[a]), float(result.time[b])) for a, b in runs_of(result.turning)]


def _shade_turning(ax: Axes, result: CoverageResult) -> None:
    """Shade the turning intervals on a time axis, labelled once for the legend."""
    for j, (t0, t1) in enumerate(turning_intervals(result)):
        ax.axvspan(
            t0,
            t1,
            color=TURNING_COLOR,
            alpha=0.18,
            lw=0,
            zorder=0,
            label="turning" if j == 0 else None,
        )


def union_height(result: CoverageResult) -> np.ndarray:
    """(T+1,) m, height of the union shape along y: max(y + R) - min(y - R) over the agents."""
    y, half = result.positions[:, :, 1], result.half_sides
    return np.max(y + half, axis=1) - np.min(y - half, axis=1)


def snapshot_samples(result: CoverageResult, n: int = N_SNAPSHOTS) -> np.ndarray:
    """`n` sample indices evenly spread over the mission, its first and last included."""
    return np.unique(np.linspace(0, len(result.time) - 1, n).round().astype(int))


# -- figures ------------------------------------------------------------------------------------


def _raster_extent(grid: CoverageGrid) -> tuple[float, float, float, float]:
    ny, nx = grid.shape
    return (grid.x0, grid.x0 + nx * grid.cell_m, grid.y0, grid.y0 + ny * grid.cell_m)


def _draw_fovs(ax: Axes, result: CoverageResult, samples: np.ndarray) -> None:
    """Outline every agent's square FoV at the given samples, each snapshot labelled with its
    time above the swarm."""
    colors = agent_colors(result.n_agents)
    for k in samples:
        xy, half = result.positions[k, :, :2], result.half_sides[k]
        for i in range(result.n_agents):
            (x, y), r = xy[i], half[i]
            ax.add_patch(
                Rectangle(
                    (x - r, y - r),
                    2 * r,
                    2 * r,
                    fill=False,
                    edgecolor=colors[i],
                    linewidth=1.6 if i == 0 else 0.9,
                    zorder=4,
                )
            )
        top = float(np.max(xy[:, 1] + half))
        ax.text(
            float(xy[0, 0]),
            top,
            f"t = {result.time[k]:.0f} s",
            ha="center",
            va="bottom",
            fontsize=7,
            color="0.15",
            zorder=7,
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.7},
        )


def plot_coverage_map(result: CoverageResult, grid: CoverageGrid) -> Figure:
    """Top view (Figs. 5.4.1-5.4.3, 5.6.1-5.6.2, 5.6.4-5.6.5): the bandwidth field (gray,
    kbit/s, light where it is high), the covered part of the target area (light blue, from the
    raster `grid`), the area's outline, the planned path (dashed orange), every agent's flown
    path (leader blue and thicker), the leader's start (round) and end (star) and the square
    FoVs of all agents at five instants."""
    fig = Figure(figsize=(10.0, 7.0), layout="constrained")
    ax = fig.add_subplot()
    area = Polygon(result.area_vertices, closed=True, transform=ax.transData)

    field = ax.imshow(
        result.bandwidth_grid,
        origin="lower",
        cmap="gray",
        alpha=0.55,
        extent=bandwidth_extent(result),
        interpolation="bilinear",
        zorder=0,
    )
    field.set_clip_path(area)
    field.set_gid("bandwidth")
    cbar = fig.colorbar(field, ax=ax, shrink=0.8, pad=0.01)
    cbar.set_label("available bandwidth [kbit/s]")

    rgba = np.zeros((*grid.shape, 4), dtype=np.uint8)  # uint8: resampled fast
    rgba[grid.covered_mask()] = np.round(255 * np.array(to_rgba(COVERED_AREA_COLOR, alpha=0.6)))
    covered = ax.imshow(
        rgba, origin="lower", extent=_raster_extent(grid), interpolation="nearest", zorder=1
    )
    covered.set_gid("covered")
    ax.plot(
        *np.vstack([result.area_vertices, result.area_vertices[:1]]).T,
        color="k",
        linewidth=1.2,
        zorder=2,
        gid="area",
    )

    colors, pos = agent_colors(result.n_agents), result.positions
    keep = _thin(len(result.time))
    for i in reversed(range(result.n_agents)):  # the leader on top of the followers
        ax.plot(
            pos[keep, i, 0],
            pos[keep, i, 1],
            color=colors[i],
            linewidth=2.2 if i == 0 else 0.8,
            alpha=1.0 if i == 0 else 0.8,
            zorder=3.5 if i == 0 else 3,
            gid=f"trail {i}",
        )
    ax.plot(
        *result.path_ref.T,
        color=PLANNED_PATH_COLOR,
        linestyle="--",
        linewidth=1.3,
        zorder=5,
        gid="planned path",
    )
    _draw_fovs(ax, result, snapshot_samples(result))
    marker = {"color": LEADER_COLOR, "markeredgecolor": "k", "linestyle": "", "zorder": 6}
    ax.plot(*pos[0, 0, :2], marker="o", markersize=9, gid="start", **marker)
    ax.plot(*pos[-1, 0, :2], marker="*", markersize=15, gid="end", **marker)

    xlim, ylim = _planar_limits(result, margin=0.03)
    ax.set(xlim=xlim, ylim=ylim, aspect="equal", xlabel="x [m]", ylabel="y [m]")
    handles = [
        Line2D([], [], color=LEADER_COLOR, linewidth=2.2, label="leader's path"),
        Line2D([], [], color="0.45", linewidth=0.8, label="followers' paths (agent colours)"),
        Line2D([], [], color=PLANNED_PATH_COLOR, linestyle="--", label="planned path"),
        Patch(facecolor=COVERED_AREA_COLOR, alpha=0.6, label="covered area"),
        Line2D([], [], color="k", linewidth=1.2, label="target area"),
        Patch(fill=False, edgecolor="0.3", label=f"FoVs at {N_SNAPSHOTS} instants"),
        Line2D([], [], marker="o", markersize=8, label="start", **marker),
        Line2D([], [], marker="*", markersize=12, label="end", **marker),
    ]
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.08),
        ncols=4,
        fontsize=8,
        frameon=False,
    )
    status = "" if result.mission_complete else " (time limit reached)"
    # The baseline's agents plan nothing: their overlap p is nan throughout.
    online = bool(np.isfinite(result.planner_p).any()) or not len(result.planner_p)
    kind = "Online planner" if online else "Boustrophedon baseline"
    ax.set_title(
        f"{kind}, N = {result.n_agents}: {100 * grid.coverage_fraction:.1f} % of the "
        f"area covered in {result.time[-1]:.0f} s{status}"
    )
    return fig


def plot_coverage_time(result: CoverageResult, grid: CoverageGrid) -> Figure:
    """Percentage of the target area covered vs time (Fig. 5.4.4 for one run), the planner's
    turning manoeuvres (and the recovery intervals, if any) shaded."""
    fig = Figure(figsize=(9.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    _shade_turning(ax, result)
    shade_recovery(ax, result)
    series = 100.0 * grid.coverage_series(len(result.time))
    ax.plot(result.time, series, color="k", linewidth=1.4, label="covered area", gid="coverage")
    final = float(series[-1]) if len(series) else 0.0
    ax.axhline(final, color="0.4", linestyle=":", linewidth=0.9, label=f"final: {final:.1f} %")
    ax.set(
        xlabel="time [s]",
        ylabel="area covered [%]",
        ylim=(0.0, 102.0),
        xlim=(result.time[0], result.time[-1]),
        title=f"Coverage of the target area over time, N = {result.n_agents}",
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    return fig


def plot_altitude_tracking(
    result: CoverageResult, *, z_bounds: tuple[float, float] | None = (6.0, 15.0)
) -> Figure:
    """Each agent's altitude z_i and its reference z_ref,i(b) vs time (Fig. 5.6.3), one panel per
    agent, shared axes; `z_bounds` (z_min, z_max) m dashed (the thesis' 6 and 15 m by default;
    None draws none)."""
    n = result.n_agents
    ncols = 1 if n <= 3 else 2 if n <= 10 else 3
    nrows = int(np.ceil(n / ncols))
    width, height = 5.0 * ncols + 1.0, 1.5 * nrows + 1.3
    # Fixed margins in inches (a constrained layout of 10 panels costs more than the plot).
    fig = Figure(figsize=(width, height))
    axes = fig.subplots(
        nrows,
        ncols,
        sharex=True,
        sharey=True,
        squeeze=False,
        gridspec_kw={
            "left": 0.75 / width,
            "right": 1 - 0.15 / width,
            "bottom": 0.55 / height,
            "top": 1 - 0.75 / height,
            "hspace": 0.12,
            "wspace": 0.1,
        },
    )
    colors = agent_colors(n)
    keep = _thin(len(result.time), 4000)
    t, z, z_ref = result.time[keep], result.positions[keep, :, 2], result.z_ref[keep]
    for i, ax in enumerate(axes.flat):
        if i >= n:  # an empty cell: the panel above it shows the time axis
            ax.remove()
            above = axes.flat[i - ncols]
            above.xaxis.set_tick_params(labelbottom=True)
            above.set_xlabel("time [s]")
            continue
        shade_recovery(ax, result)
        ax.plot(t, z_ref[:, i], color="k", linewidth=0.7, label="reference $z_{ref,i}(b_i)$")
        ax.plot(t, z[:, i], color=colors[i], linewidth=1.4, label="altitude $z_i$")
        if z_bounds is not None:
            for j, bound in enumerate(z_bounds):
                ax.axhline(
                    bound,
                    color="tab:red",
                    linestyle="--",
                    linewidth=0.8,
                    label="$z_{min}$, $z_{max}$" if j == 0 else None,
                )
        ax.text(
            0.01,
            0.94,
            _label(i),
            transform=ax.transAxes,
            ha="left",
            va="top",
            fontsize=8,
            bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1.5},
        )
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("z [m]")
    first = axes.flat[0]
    if z_bounds is not None:
        pad = 0.06 * (z_bounds[1] - z_bounds[0])
        first.set_ylim(z_bounds[0] - pad, z_bounds[1] + pad)
    first.set_xlim(result.time[0], result.time[-1])
    handles, labels = first.get_legend_handles_labels()
    fig.legend(
        handles,
        labels,
        loc="upper center",
        bbox_to_anchor=(0.5, 1 - 0.33 / height),
        ncols=len(handles),
        fontsize=8,
        frameon=False,
    )
    fig.suptitle(f"Altitude tracking, N = {n}", y=1 - 0.06 / height, va="top")
    return fig


def plot_planner(
    result: CoverageResult, *, l_thr_pct: float = 20.0, h_thr_pct: float = 60.0
) -> Figure:
    """The overlap p (%) the planner decided each step on, against its band [L_thr, H_thr]
    (Algorithm 1; the thesis' 20 and 60 % by default), turning manoeuvres shaded; and the height
    of the swarm's union shape max(y + R) - min(y - R) (m) it turns by (Eq. (5.6))."""
    fig = Figure(figsize=(9.0, 6.0), layout="constrained")
    ax_p, ax_h = fig.subplots(2, 1, sharex=True)
    for ax in (ax_p, ax_h):
        _shade_turning(ax, result)
        shade_recovery(ax, result)
        ax.grid(alpha=0.3)
    ax_p.axhspan(
        l_thr_pct,
        h_thr_pct,
        color=BAND_COLOR,
        alpha=0.15,
        lw=0,
        zorder=0.5,
        label=f"band [$L_{{thr}}$, $H_{{thr}}$] = [{l_thr_pct:g}, {h_thr_pct:g}] %",
    )
    for bound in (l_thr_pct, h_thr_pct):
        ax_p.axhline(bound, color=BAND_COLOR, linewidth=0.8, zorder=0.6)
    keep = _thin(len(result.planner_p), 6000)
    ax_p.plot(
        result.time[:-1][keep],
        result.planner_p[keep],
        color="k",
        linewidth=0.7,
        label="overlap p",
        gid="overlap",
    )
    ax_p.set(
        ylabel="overlap p [%]",
        ylim=(-2.0, 102.0),
        title="Planner: overlap of the shifted union shape (Algorithm 1)",
    )
    handles, labels = ax_p.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda j: labels[j] != "overlap p")
    ax_p.legend(
        [handles[j] for j in order],
        [labels[j] for j in order],
        loc="upper right",
        fontsize=8,
        ncols=len(order),
    )
    keep = _thin(len(result.time), 6000)
    ax_h.plot(
        result.time[keep],
        union_height(result)[keep],
        color=LEADER_COLOR,
        linewidth=1.2,
        label="union-shape height",
        gid="union height",
    )
    ax_h.set(
        xlabel="time [s]",
        ylabel="height [m]",
        xlim=(result.time[0], result.time[-1]),
        title="Height of the union shape, max$(y_i + R_i)$ - min$(y_i - R_i)$",
    )
    ax_h.set_ylim(bottom=0.0)
    return fig


def save_coverage_plots(
    result: CoverageResult,
    folder: str | Path,
    *,
    cell_m: float,
    z_bounds: tuple[float, float] | None = (6.0, 15.0),
    l_thr_pct: float = 20.0,
    h_thr_pct: float = 60.0,
    grid: CoverageGrid | None = None,
) -> None:
    """Write coverage_map.png, coverage_time.png, altitude.png, planner.png and min_distance.png
    into `folder`, the covered area counted on a raster of `cell_m` m cells
    (`metrics.coverage_grid`; pass it as `grid` if already built, it is the costliest part).
    The other optional keys are the scenario's (`altitude.z_min_m`, `altitude.z_max_m`) and
    `planner.l_thr_pct`, `planner.h_thr_pct`, which the result does not hold."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    if grid is None:
        grid = coverage_grid(result, cell_m=cell_m)
    builders = {
        "coverage_map.png": lambda: plot_coverage_map(result, grid),
        "coverage_time.png": lambda: plot_coverage_time(result, grid),
        "altitude.png": lambda: plot_altitude_tracking(result, z_bounds=z_bounds),
        "planner.png": lambda: plot_planner(result, l_thr_pct=l_thr_pct, h_thr_pct=h_thr_pct),
        "min_distance.png": lambda: plot_min_distance(result),
    }
    save_figures(builders, out)
