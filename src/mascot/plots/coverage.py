"""Study-level coverage plots: the ch. 4 tables next to the thesis' values."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_ch4_summary"]


def plot_ch4_summary(
    *,
    sizes: Sequence[int],
    norm_area: dict[str, Sequence[float]],
    thesis_area: dict[str, Sequence[float]],
    speeds: Sequence[float],
    speed_eta: Sequence[tuple[float, float]],
    thesis_speed_eta: Sequence[float],
) -> Figure:
    """Left: Table 4.2 (normalised area vs N per path), ours solid, thesis dashed.
    Right: efficiency eta vs the leader's speed limit (mean +- std over seeds) and the thesis'."""
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    colors = {"sine": "tab:blue", "road": "tab:orange", "semicircle": "tab:green"}
    for path, values in norm_area.items():
        c = colors.get(path)
        ax1.plot(sizes, values, "o-", color=c, label=f"{path} (ours)")
        ax1.plot(sizes, thesis_area[path], "s--", color=c, alpha=0.6, label=f"{path} (thesis)")
    ax1.set_xticks(list(sizes))
    ax1.set_xlabel("number of agents N")
    ax1.set_ylabel("covered area / covered area at N = 3")
    ax1.set_title("Table 4.2: coverage grows with N")
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=8, ncol=2)
    mean = np.array([m for m, _ in speed_eta])
    std = np.array([s for _, s in speed_eta])
    ax2.errorbar(speeds, mean, yerr=std, fmt="o-", capsize=4, label="ours (mean ± std over seeds)")
    ax2.plot(speeds, thesis_speed_eta, "s--", color="gray", label="thesis")
    ax2.set_xlabel("leader speed limit u_xy,max (m/s)")
    ax2.set_ylabel("efficiency η = 1 - T_S / T_tot")
    ax2.set_title("Efficiency vs leader speed, N = 5, sine path")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8)
    return fig
