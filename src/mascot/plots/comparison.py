"""Figures of `mascot compare`: covered areas on one map (Fig. 7.4.5) and CP(t) (Fig. 7.4.6)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from shapely.geometry.base import BaseGeometry

from mascot.metrics.coverage import swept_area
from mascot.metrics.formation import circularity, mission_samples
from mascot.plots.files import TAB10, save_figures
from mascot.plots.swarm import TopView, _polygon_path, _polygons

__all__ = [
    "comparison_figures",
    "plot_circularity",
    "plot_coverage_comparison",
    "save_comparison_plots",
]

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


def plot_circularity(
    series: dict[str, tuple[np.ndarray, np.ndarray]], colors: tuple[str, ...] = TAB10
) -> Figure:
    """Circularity CP(t) (7.39) of one or more runs: label -> (time s, CP); Fig. 7.4.6."""
    fig = Figure(figsize=(9.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    for (label, (t, cp)), color in zip(series.items(), colors, strict=False):
        ax.plot(t, cp, lw=1.0, color=color, label=f"{label} (mean {cp.mean():.2f})")
    ax.set(xlabel="t [s]", ylabel="CP(t)", ylim=(0, 1))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=9)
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


def comparison_figures(results: dict[str, TopView], out_dir: Path, *, sample_s: float) -> None:
    """Figs. 7.4.5 and 7.4.6 from several runs' results over the same area (label -> any
    swarm result with a camera footprint), sampled every `sample_s` s of their missions."""
    covered, cps = {}, {}
    for label, result in results.items():
        t, pos = mission_samples(result, sample_s)
        covered[label] = swept_area(pos, aperture_deg=result.aperture_deg)
        cps[label] = (t, circularity(pos, aperture_deg=result.aperture_deg))
    first = next(iter(results.values()))
    save_comparison_plots(covered, cps, first.path_xy, out_dir, target=first.area_polygon)
