"""Figures of the ch. 5 study (`mascot reproduce ch5`) drawn from its summary: Fig. 5.4.4,
the coverage of the target area over time for several N on one axis."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from mascot.plots.files import TAB10

__all__ = ["plot_coverage_curves"]


def plot_coverage_curves(time_s: np.ndarray, curves: dict[str, list[float]], seeds: int) -> Figure:
    """Coverage (%) over time (s), one curve per N (the mean over `seeds` bandwidth seeds; a
    finished mission holds its final coverage), Fig. 5.4.4."""
    fig = Figure(figsize=(7.5, 4.5), layout="constrained")
    ax = fig.add_subplot()
    for k, (n, curve) in enumerate(curves.items()):
        ax.plot(time_s, curve, color=TAB10[k % len(TAB10)], linewidth=1.6, label=f"N = {n}")
    ax.set(xlabel="time (s)", ylabel="covered share of the target area (%)", ylim=(0, 101),
           xlim=(0, float(time_s[-1])))  # fmt: skip
    ax.set_title(f"Coverage over time, rectangle 100 x 60 m, mean of {seeds} seeds")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    return fig
