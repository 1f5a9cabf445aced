"""Figures of a grid-formation mission (thesis ch. 7, Figs. 7.4.1-7.4.4, plus CP(t)).

Every function takes a `GridResult` and returns a Figure built without pyplot. Times are
mission time (t = 0 when the mission proper starts, after any rendezvous).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from shapely.geometry.base import BaseGeometry

from mascot.metrics.coverage import swept_area
from mascot.metrics.formation import circularity, mission_samples
from mascot.plots.comparison import plot_circularity
from mascot.plots.files import save_figures
from mascot.plots.swarm import LEADER_COLOR, _draw_covered_2d, _planar_limits, agent_colors
from mascot.systems.grid.result import GridResult

__all__ = [
    "SNAPSHOT_TIMES_S",
    "plot_altitude_tracking",
    "plot_control_inputs",
    "plot_grid_coverage",
    "plot_leader_velocity",
    "plot_rendezvous",
    "save_grid_plots",
]

SNAPSHOT_TIMES_S = (10.4, 150.0)  # the snapshots of Fig. 7.4.1
COVERED_BLUE = "lightskyblue"
PATH_COLOR = "tab:orange"
_AXES = ("x", "y", "z")
_TRANSIENT_S = 5.0  # control inputs: the initial climb, drawn clipped


def _mission_time(result: GridResult) -> np.ndarray:
    return result.time[result.mission_start :] - result.time[result.mission_start]


def _cell_label(result: GridResult, a: int) -> str:
    r, c = result.cells[a]
    return "leader (0, 0)" if a == 0 else f"({r}, {c})"


def plot_grid_coverage(result: GridResult, covered: BaseGeometry | None = None) -> Figure:
    """Fig. 7.4.1: covered area, path, trajectories and two footprint snapshots on the plane."""
    k0 = result.mission_start
    pos = result.positions[k0:]
    fig = Figure(figsize=(9.0, 6.5), layout="constrained")
    ax = fig.add_subplot()
    _draw_covered_2d(ax, covered, alpha=0.5, color=COVERED_BLUE)
    for a in range(1, result.n_agents):
        ax.plot(
            *pos[:, a, :2].T, color="0.45", linewidth=0.7, label="followers" if a == 1 else None
        )
    ax.plot(*pos[:, 0, :2].T, color=LEADER_COLOR, linewidth=2.2, label="leader")
    ax.plot(*result.path_xy.T, "--", color=PATH_COLOR, linewidth=1.4, label="reference path")
    ax.plot(*pos[0, 0, :2], "o", color="k", markersize=7, label="start")
    ax.plot(*pos[-1, 0, :2], "*", color="k", markersize=11, label="end")
    t = _mission_time(result)
    for j, ts in enumerate(SNAPSHOT_TIMES_S):
        k = int(np.searchsorted(t, min(ts, t[-1])))
        d = result.half_sides[k0 + k]
        for a in range(result.n_agents):
            x, y = pos[k, a, :2]
            ax.add_patch(
                Rectangle(
                    (x - d[a], y - d[a]),
                    2 * d[a],
                    2 * d[a],
                    fill=False,
                    edgecolor=("k", "tab:red")[j],
                    linewidth=0.9,
                    label=f"FoVs at t = {t[k]:.1f} s" if a == 0 else None,
                )
            )
        ax.plot(*pos[k, 0, :2], "+", color=("k", "tab:red")[j], markersize=12, mew=2)
    xlim, ylim = _planar_limits(result)
    ax.set(xlim=xlim, ylim=ylim, aspect="equal", xlabel="x [m]", ylabel="y [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.1), ncols=4, fontsize=8)
    area = f", {covered.area:.0f} m² covered" if covered is not None else ""
    ax.set_title(f"Grid formation, N = {result.n_agents}{area}")
    return fig


def plot_altitude_tracking(result: GridResult) -> Figure:
    """Fig. 7.4.2: altitude z and its bandwidth reference z^r (4.19) for each agent."""
    k0, n = result.mission_start, result.n_agents
    t = _mission_time(result)
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig = Figure(figsize=(3.3 * cols, 2.2 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False).ravel()
    for a, ax in enumerate(axes):
        if a >= n:
            ax.set_visible(False)
            continue
        ax.plot(t[:-1], result.references[k0:, a, 2], color="tab:orange", lw=1.0, label="$z^r$")
        ax.plot(t, result.positions[k0:, a, 2], color=LEADER_COLOR, lw=1.0, label="z")
        ax.set_title(_cell_label(result, a), fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.supxlabel("t [s]")
    fig.supylabel("altitude [m]")
    return fig


def plot_control_inputs(result: GridResult) -> Figure:
    """Fig. 7.4.3: accelerations u_x, u_y, u_z of (7.27) for every agent."""
    k0 = result.mission_start
    t = _mission_time(result)[:-1]
    colors = agent_colors(result.n_agents)
    u = result.inputs[k0:]
    fig = Figure(figsize=(9.0, 6.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for c, ax in enumerate(axes):
        # The first seconds' climb to z^r peaks far above the rest: clip it so the mission shows.
        settled = np.abs(u[t > _TRANSIENT_S, :, c])
        peak = float(np.abs(u[..., c]).max()) if u.size else 0.0
        if settled.size and 1.2 * settled.max() < peak:
            lim = 1.2 * settled.max()
            ax.set_ylim(-lim, lim)
            ax.text(
                0.01,
                0.92,
                f"clipped: peak {peak:.2g} m/s² before t = {_TRANSIENT_S:g} s",
                transform=ax.transAxes,
                fontsize=8,
            )
        for a in range(result.n_agents):
            ax.plot(
                t,
                u[:, a, c],
                color=colors[a],
                lw=1.2 if a == 0 else 0.7,
                label=_cell_label(result, a),
            )
        ax.set_ylabel(f"$u_{_AXES[c]}$ [m/s²]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(ncols=5, fontsize=7, loc="upper right")
    return fig


def plot_leader_velocity(result: GridResult) -> Figure:
    """Fig. 7.4.4: the leader's velocity components inside the bound +-M."""
    k0, m = result.mission_start, result.m_mps
    t = _mission_time(result)
    fig = Figure(figsize=(9.0, 5.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for c, ax in enumerate(axes):
        ax.plot(t, result.velocities[k0:, 0, c], color=LEADER_COLOR, lw=1.0)
        for bound in (-m, m):
            ax.axhline(bound, color="tab:red", linestyle="--", lw=1.0)
        ax.set(ylabel=f"$v_{_AXES[c]}$ [m/s]", ylim=(-1.15 * m, 1.15 * m))
        ax.grid(alpha=0.3)
    axes[0].set_title(f"Leader velocities; dashed: the bound ±M = ±{m:g} m/s")
    axes[-1].set_xlabel("t [s]")
    return fig


def plot_rendezvous(result: GridResult) -> Figure:
    """Rendezvous into the grid: paths from the random starts to the cells, and the smallest
    distance between two agents over time against the safety distance."""
    from mascot.metrics.coverage import min_pairwise_distance

    k0 = result.mission_start
    pos = result.positions[: k0 + 1]
    colors = agent_colors(result.n_agents)
    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    ax, ax_d = fig.subplots(1, 2, width_ratios=(1.2, 1.0))
    for a in range(result.n_agents):
        ax.plot(*pos[:, a, :2].T, color=colors[a], lw=1.2)
        ax.plot(*pos[0, a, :2], "o", color=colors[a], markeredgecolor="k")
        d = result.half_sides[k0, a]
        x, y = pos[-1, a, :2]
        ax.add_patch(Rectangle((x - d, y - d), 2 * d, 2 * d, fill=False, edgecolor=colors[a]))
        ax.annotate(_cell_label(result, a), (x, y), fontsize=7, ha="center", va="center")
    ax.set(
        aspect="equal", xlabel="x [m]", ylabel="y [m]", title="From random starts (o) to the grid"
    )
    ax.grid(alpha=0.3)
    d_min = min_pairwise_distance(result)[: k0 + 1]
    ax_d.plot(result.time[: k0 + 1], d_min, color="k", lw=1.0, label="closest pair")
    ax_d.axhline(2 * result.r_safe_m, color="tab:red", ls="--", label="safety distance 2 r_safe")
    ax_d.set(xlabel="t [s]", ylabel="distance [m]", ylim=(0, None), title="Smallest distance")
    ax_d.grid(alpha=0.3)
    ax_d.legend(fontsize=8)
    return fig


def save_grid_plots(result: GridResult, out_dir: str | Path, *, sample_s: float) -> list[Path]:
    """Write the ch. 7 figures of one run as PNGs into `out_dir`."""
    t, sampled = mission_samples(result, sample_s)
    covered = swept_area(sampled, aperture_deg=result.aperture_deg)
    cp = circularity(sampled, aperture_deg=result.aperture_deg)
    figures = {
        "coverage_trajectories.png": lambda: plot_grid_coverage(result, covered),
        "altitude_tracking.png": lambda: plot_altitude_tracking(result),
        "control_inputs.png": lambda: plot_control_inputs(result),
        "leader_velocity.png": lambda: plot_leader_velocity(result),
        "circularity.png": lambda: plot_circularity({"grid formation": (t, cp)}),
    }
    if result.mission_start > 0:
        figures["rendezvous.png"] = lambda: plot_rendezvous(result)
    return save_figures(figures, out_dir)
