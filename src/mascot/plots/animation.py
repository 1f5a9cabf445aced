"""Animated GIF of a swarm mission seen from above.

The figure is built once without pyplot and its artists are updated frame by frame, so a
200-frame GIF takes a few seconds. The covered area so far is rasterised: every footprint of
every sample up to the current frame is burnt into a boolean image of cell side ~1/400 of the
view, which is exact up to one cell and much faster than a growing shapely union.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from mascot.plots.swarm import (
    COVERED_COLOR,
    LEADER_COLOR,
    TopView,
    _draw_area,
    _planar_limits,
    agent_colors,
)

__all__ = ["save_mission_gif"]

_RASTER_CELLS = 400
_COVERED_ALPHA = 0.6
_GIF_DPI = 80


def _frame_samples(n_samples: int, max_frames: int) -> np.ndarray:
    """At most `max_frames` sample indices evenly spread over [0, n_samples - 1], both ends in."""
    count = max(2, min(max_frames, n_samples))
    return np.unique(np.linspace(0, n_samples - 1, count).round().astype(int))


def _squares(centres: np.ndarray, half_sides: np.ndarray) -> np.ndarray:
    """(N, 4, 2) m, corners of the square footprints with centres (N, 2) and half sides (N,)."""
    unit = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    return centres[:, None, :] + half_sides[:, None, None] * unit[None, :, :]


def _burn_footprints(
    mask: np.ndarray, origin: np.ndarray, cell: float, centres: np.ndarray, half_sides: np.ndarray
) -> None:
    """Set True the cells of `mask` (ny, nx) covered by squares with centres (M, 2) m.

    `origin` (2,) m is the lower-left corner of cell (0, 0) and `cell` its side in m.
    """
    lo = np.floor((centres - half_sides[:, None] - origin) / cell).astype(int)
    hi = np.ceil((centres + half_sides[:, None] - origin) / cell).astype(int)
    ny, nx = mask.shape
    lo = np.clip(lo, 0, [nx, ny])
    hi = np.clip(hi, 0, [nx, ny])
    for (i0, j0), (i1, j1) in zip(lo, hi, strict=True):
        mask[j0:j1, i0:i1] = True


def _draw_static_view(
    ax: Axes, result: TopView, xlim: np.ndarray, ylim: np.ndarray, covered_so_far: bool
) -> None:
    """Draw what every frame shares: limits (m), target area, reference path and legend."""
    ax.set(xlim=xlim, ylim=ylim, aspect="equal", xlabel="x [m]", ylabel="y [m]")
    ax.grid(alpha=0.3)
    _draw_area(ax, result)
    ax.plot(*result.path_xy.T, color="k", linestyle="--", linewidth=1.0)
    handles = [
        Line2D([], [], color=LEADER_COLOR, linewidth=2.2, label="leader"),
        Line2D([], [], color="k", linestyle="--", label="reference path"),
        Patch(fill=False, edgecolor="0.4", label="target area"),
    ]
    if covered_so_far:
        handles.append(Patch(facecolor=COVERED_COLOR, alpha=_COVERED_ALPHA, label="covered so far"))
    ax.legend(handles=handles, loc="upper left", fontsize=8)


def save_mission_gif(
    result: TopView,
    path: str | Path,
    *,
    fps: int = 10,
    max_frames: int = 200,
    covered_so_far: bool = True,
) -> Path:
    """Write a top-view animation of the mission as a GIF and return its path.

    Each frame shows the reference path, the target area, each agent's trail and square
    footprint (leader thicker, in blue), the area covered so far in gray (if `covered_so_far`),
    and the time in s with the swarm's state (`result.phase`). Time is subsampled to at most
    `max_frames` frames, played at `fps` frames per second.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    pos = result.positions
    half = result.half_sides
    colors = agent_colors(result.n_agents)
    xlim, ylim = _planar_limits(result)

    fig = Figure(figsize=(7.0, 5.6))
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.09, top=0.93)
    ax = fig.add_subplot()
    _draw_static_view(ax, result, xlim, ylim, covered_so_far)

    cell = max(np.ptp(xlim), np.ptp(ylim)) / _RASTER_CELLS
    origin = np.array([xlim[0], ylim[0]])
    mask = np.zeros((int(np.ceil(np.ptp(ylim) / cell)), int(np.ceil(np.ptp(xlim) / cell))), bool)
    rgba = np.zeros((*mask.shape, 4))
    rgba[..., :3] = to_rgba(COVERED_COLOR)[:3]
    image = ax.imshow(
        rgba,
        origin="lower",
        extent=(*xlim, *ylim),
        interpolation="nearest",
        zorder=0,
        visible=covered_so_far,
    )
    trails = [
        ax.plot([], [], color=c, linewidth=1.6 if i == 0 else 0.9)[0] for i, c in enumerate(colors)
    ]
    squares = PolyCollection(
        [],
        facecolors="none",
        edgecolors=colors,
        linewidths=[2.2] + [1.2] * (result.n_agents - 1),
        zorder=3,
    )
    ax.add_collection(squares)
    title = ax.set_title("")

    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(path), dpi=_GIF_DPI):
        previous = 0
        for k in _frame_samples(len(result.time), max_frames):
            if covered_so_far:
                _burn_footprints(
                    mask,
                    origin,
                    cell,
                    pos[previous : k + 1, :, :2].reshape(-1, 2),
                    half[previous : k + 1].reshape(-1),
                )
                rgba[..., 3] = _COVERED_ALPHA * mask
                image.set_data(rgba)
            previous = k + 1
            squares.set_verts(_squares(pos[k, :, :2], half[k]))
            for i, trail in enumerate(trails):
                trail.set_data(pos[: k + 1, i, 0], pos[: k + 1, i, 1])
            phase = result.phase(k)
            title.set_text(f"t = {result.time[k]:.1f} s" + (f", state: {phase}" if phase else ""))
            writer.grab_frame()
    return path
