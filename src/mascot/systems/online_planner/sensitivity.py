"""Sensitivity of a ch. 5 mission to one shared NMPC weight (thesis Sec. 5.7, Figs. 5.7.1-5.7.4):
the four metrics it shows and their figure.

The thesis varies one weight around Optuna's value, the others unchanged, every mission capped
at 800 s, and plots coverage percentage, mission duration, control effort (sum over agents and
samples of |u_i|^2, `control_effort`) and path length against it, Optuna's value in red.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = ["PANELS", "panel_values", "plot_sensitivity"]

# (key in sensitivity.json, dotted metrics.json key, axis label) of the four panels.
PANELS = (
    ("coverage_pct", "coverage_pct", "coverage (%)"),
    ("mission_time_s", "mission_time_s", "mission duration (s)"),
    ("control_effort", "control_effort", "control effort Σ|u|² (m²/s²)"),
    ("path_length_m", "path_length_m.total", "path length, all agents (m)"),
)
_LABELS = {"w_p": "w_p", "w_l": "w_l", "w_f": "w_f", "w_z": "w_z", "w_u": "w_u", "w_du": "w_Δu"}


def panel_values(metrics: Mapping[str, Any]) -> dict[str, Any]:
    """The four panels' numbers of one mission, and whether it finished and stayed cohesive."""
    out: dict[str, Any] = {}
    for key, dotted, _ in PANELS:
        node: Any = metrics
        for part in dotted.split("."):
            node = node[part]
        out[key] = node
    out["mission_complete"] = metrics["mission_complete"]
    out["detachment_events"] = metrics["detachment_events"]
    out["detachment_risk_events"] = metrics["detachment_risk_events"]
    return out


def plot_sensitivity(
    weight: str,
    rows: Sequence[Mapping[str, Any]],
    scenario: Mapping[str, Any] | None,
    *,
    max_time_s: float,
    title: str = "",
) -> Figure:
    """Four panels against the weight (log x axis): one point per finished value (`rows`,
    sensitivity.json's: "value", the panels' keys, "mission_complete", "error"), an open marker
    for a mission stopped by the time limit. `scenario` is the centre's own run (its
    "values": the distinct values its costs give the weight, and the panels' keys): a red
    marker at its value or, when its costs disagree, at their geometric mean with a bar across
    them. A failed run is left out."""
    label = _LABELS.get(weight, weight)
    fig = Figure(figsize=(10.0, 7.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    done = sorted((r for r in rows if r.get("error") is None), key=lambda r: r["value"])
    x = np.array([float(r["value"]) for r in done])
    complete = np.array([bool(r["mission_complete"]) for r in done], dtype=bool)
    own = scenario if scenario and scenario.get("error") is None else None
    own_values = [float(v) for v in (own or {}).get("values", []) if v > 0]
    for ax, (key, _, ylabel) in zip(axes, PANELS, strict=True):
        y = np.array([float(r[key]) for r in done])
        ax.plot(x, y, color="tab:blue", linewidth=1.2, zorder=2)
        ax.scatter(x[complete], y[complete], s=36, color="tab:blue", zorder=3,
                   label="mission complete")  # fmt: skip
        if (~complete).any():
            ax.scatter(x[~complete], y[~complete], s=36, facecolors="white",
                       edgecolors="tab:blue", zorder=3,
                       label=f"stopped at the {max_time_s:g} s limit")  # fmt: skip
        if own is not None and own_values:
            lo, hi = min(own_values), max(own_values)
            at = float(np.sqrt(lo * hi))
            shown = ", ".join(f"{v:g}" for v in own_values)
            err = None if lo == hi else [[at - lo], [hi - at]]
            ax.errorbar([at], [float(own[key])], xerr=err, fmt="o", color="tab:red",
                        markersize=8, capsize=4, zorder=4,
                        label=f"the centre's {label} = {shown}")  # fmt: skip
        if key == "mission_time_s":
            ax.axhline(max_time_s, color="gray", linestyle=":", linewidth=1,
                       label=f"time limit {max_time_s:g} s")  # fmt: skip
        if key == "coverage_pct":  # a percentage: never above 100, often flat at it
            low = min([*y, *([float(own[key])] if own is not None else [])], default=100.0)
            ax.set_ylim(max(0.0, low - 5.0), 101.0)
        ax.set_xscale("log")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[2:]:
        ax.set_xlabel(label)
    handles, names = axes[1].get_legend_handles_labels()
    axes[1].legend(handles, names, loc="best", fontsize="small")
    fig.suptitle(title or f"Sensitivity analysis for {label}")
    return fig
