"""Figures of `mascot compare`: covered areas on one map (Fig. 7.4.5) and CP(t) (Fig. 7.4.6)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from shapely.geometry.base import BaseGeometry

from mascot.plots.files import TAB10, save_figures
from mascot.plots.swarm import _polygon_path, _polygons
from mascot.systems.grid.plots import plot_circularity

__all__ = ["plot_coverage_comparison", "save_comparison_plots"]

# Fig. 7.4.5 draws the grid's border in orange and the ch. 4 one in light blue.
_BORDERS = ("tab:orange", "tab:blue", *TAB10[2:])


def plot_coverage_comparison(
    covered: dict[str, BaseGeometry], path_xy: np.ndarray, target: BaseGeometry
) -> Figure:
    """The area each run covered, as filled outlines over the shared path and the target
    area (black); the legend gives the area inside the target and in all; Fig. 7.4.5."""
    fig = Figure(figsize=(9.0, 7.0), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(*target.exterior.xy, color="black", linewidth=1.5, label="target area")
    for (label, region), color in zip(covered.items(), _BORDERS, strict=False):
        inside = region.intersection(target).area
        for j, polygon in enumerate(_polygons(region)):
            ax.add_patch(
                PathPatch(
                    _polygon_path(polygon),
                    facecolor=color,
                    alpha=0.18,
                    edgecolor=color,
                    linewidth=2.0,
                    label=f"{label}: {inside:,.0f} m² in target ({region.area:,.0f} m² in all)"
                    if j == 0
                    else None,
                )
            )
    ax.plot(*path_xy.T, "k--", linewidth=1.2, label="reference path")
    ax.autoscale_view()
    ax.set(aspect="equal", xlabel="x [m]", ylabel="y [m]", title="Covered area")
    ax.grid(alpha=0.3)
    fig.legend(loc="outside lower center", ncols=2, fontsize=9)
    return fig


def save_comparison_plots(
    covered: dict[str, BaseGeometry],
    circularity: dict[str, tuple[np.ndarray, np.ndarray]],
    path_xy: np.ndarray,
    out_dir: str | Path,
    *,
    target: BaseGeometry,
) -> list[Path]:
    return save_figures(
        {
            "coverage_comparison.png": lambda: plot_coverage_comparison(covered, path_xy, target),
            "circularity_comparison.png": lambda: plot_circularity(circularity, _BORDERS),
        },
        out_dir,
    )
