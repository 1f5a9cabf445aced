"""Figures of one event-triggered DMPC mission (thesis ch. 6): the top view with broadcasts
(Fig. 6.6.2), altitudes against H(b), the minimum distance (Fig. 6.6.7), the trigger heatmap
(Fig. 6.6.8) and the deviations against epsilon. Built without pyplot."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from mascot.plots.files import save_figures
from mascot.plots.swarm import agent_colors
from mascot.systems.et_dmpc.metrics import IN_FLIGHT_S, min_distance_over_time
from mascot.systems.et_dmpc.result import EtDmpcResult

__all__ = [
    "plot_altitudes",
    "plot_deviation",
    "plot_min_distance",
    "plot_top_view",
    "plot_trigger_heatmap",
    "save_et_dmpc_plots",
]


def _label(i: int) -> str:
    return "leader" if i == 0 else f"follower {i}"


def plot_top_view(result: EtDmpcResult) -> Figure:
    """Trajectories over the area, the leader's reference, and where each agent broadcast."""
    fig = Figure(figsize=(8.0, 6.5), layout="constrained")
    ax = fig.add_subplot()
    ax.add_patch(Polygon(result.area_vertices, closed=True, fill=False, edgecolor="k",
                         linestyle=":", label="target area"))  # fmt: skip
    ax.plot(*result.reference[:, :2].T, "--", color="k", linewidth=1.0, label="leader reference")
    for i, c in enumerate(agent_colors(result.n_agents)):
        p = result.positions[:, i]
        ax.plot(p[:, 0], p[:, 1], color=c, linewidth=1.6 if i == 0 else 1.0, label=_label(i))
        sent = p[:-1][result.broadcast[:, i]]
        ax.plot(sent[:, 0], sent[:, 1], ".", color=c, markersize=3)
    ax.plot([], [], ".", color="0.3", label="broadcasts (dots)")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"{result.protocol} protocol, eps = {result.epsilon:g}: rho = {result.broadcast.mean():.2f}"
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return fig


def plot_altitudes(result: EtDmpcResult) -> Figure:
    """Altitude of each agent against the altitude its bandwidth supports, H(b_i) (4.19)."""
    fig = Figure(figsize=(9.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    t = result.time
    for i, c in enumerate(agent_colors(result.n_agents)):
        ax.plot(t, result.positions[:, i, 2], color=c, label=f"z, {_label(i)}")
        ax.plot(t[:-1], result.z_bw[:, i], ":", color=c, linewidth=1.0)
    ax.plot([], [], ":", color="0.3", label="H(b_i), dotted")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("altitude [m]")
    ax.legend(fontsize=8, ncol=2)
    return fig


def plot_min_distance(result: EtDmpcResult) -> Figure:
    """Fig. 6.6.7 for one run: the closest pair over time against d_safe and d_min (6.17)."""
    fig = Figure(figsize=(9.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    d = min_distance_over_time(result)
    ax.plot(result.time, d, color="tab:blue", label="min_{i<j} ||p_i - p_j||")
    ax.axhline(result.d_safe_m, color="tab:red", label=f"d_safe = {result.d_safe_m:g} m")
    if result.d_min_m > result.d_safe_m:
        ax.axhline(result.d_min_m, color="tab:orange", linestyle="--",
                   label=f"d_min = {result.d_min_m:.3f} m (6.17)")  # fmt: skip
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance [m]")
    ax.set_title(f"closest approach {d.min():.2f} m (margin {d.min() - result.d_safe_m:.2f} m)")
    ax.legend()
    return fig


def plot_trigger_heatmap(result: EtDmpcResult) -> Figure:
    """Fig. 6.6.8: who broadcast at which step (blue: broadcast)."""
    fig = Figure(figsize=(10.0, 0.45 * result.n_agents + 1.6), layout="constrained")
    ax = fig.add_subplot()
    ax.imshow(
        result.broadcast.T,
        aspect="auto",
        interpolation="nearest",
        cmap=ListedColormap(["white", "tab:blue"]),
        extent=(0, result.steps, result.n_agents - 0.5, -0.5),
    )
    ax.set_yticks(range(result.n_agents), [_label(i) for i in range(result.n_agents)])
    ax.set_xlabel("step k")
    ax.set_title(f"broadcasts: rho = {result.broadcast.mean():.3f}")
    return fig


def plot_deviation(result: EtDmpcResult) -> Figure:
    """e_i(k) of (6.15) per agent against the threshold epsilon. The axis is scaled to the
    flight after the start transient: the first plans, measured against the announced hover
    (a normaliser near 0), reach 1e6 and would flatten the rest; how high they go is noted."""
    fig = Figure(figsize=(9.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    t = result.time[:-1]
    e = np.where(np.isfinite(result.deviation), result.deviation, np.nan)
    for i, c in enumerate(agent_colors(result.n_agents)):
        ax.plot(t, e[:, i], color=c, linewidth=0.8, label=_label(i))
    if result.protocol == "event":
        ax.axhline(result.epsilon, color="k", linestyle="--", label=f"eps = {result.epsilon:g}")
    ax.set_yscale("log")
    flight = e[t >= IN_FLIGHT_S]
    shown = flight[np.isfinite(flight) & (flight > 0)]
    if shown.size:
        top = 3.0 * max(float(shown.max()), result.epsilon)
        ax.set_ylim(max(float(shown.min()) / 3.0, 1e-12), top)
        start = float(np.nanmax(e[t < IN_FLIGHT_S], initial=0.0))
        if start > top:
            note = f"start (t < {IN_FLIGHT_S:g} s): up to {start:.2g}, off the axis"
            ax.annotate(note, xy=(0.01, 0.97), xycoords="axes fraction", va="top", fontsize=8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("deviation e_i(k)")
    ax.legend(fontsize=8, ncol=2, loc="lower right")
    return fig


def save_et_dmpc_plots(result: EtDmpcResult, folder: Path) -> list[Path]:
    return save_figures(
        {
            "top_view.png": lambda: plot_top_view(result),
            "altitudes.png": lambda: plot_altitudes(result),
            "min_distance.png": lambda: plot_min_distance(result),
            "trigger_heatmap.png": lambda: plot_trigger_heatmap(result),
            "deviation.png": lambda: plot_deviation(result),
        },
        folder,
    )
