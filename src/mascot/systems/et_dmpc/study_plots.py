"""Figures of the ch. 6 study (`mascot reproduce ch6`), drawn from its summary: Figs. 6.6.3
(rho vs eps), 6.6.4 (RMSE vs eps), 6.6.5 (Pareto front), 6.6.6 (periodic baselines), 6.6.7
(minimum distance of every run) and 6.6.9 (scalability), plus solve time against N."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from mascot.plots.files import TAB10, save_figures

__all__ = ["save_study_figures"]

_EXP_COLOR = {"A": TAB10[0], "B": TAB10[1], "C": TAB10[2]}


def _curve(by_eps: dict, key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    eps = np.array([float(e) for e in by_eps])
    mean = np.array([np.mean(p[key]) for p in by_eps.values()])
    std = np.array([np.std(p[key], ddof=1) if len(p[key]) > 1 else 0.0 for p in by_eps.values()])
    return eps, mean, std


def _versus_eps(summary: dict, key: str, ylabel: str, baseline: bool) -> Figure:
    fig = Figure(figsize=(7.5, 4.5), layout="constrained")
    ax = fig.add_subplot()
    for x, by_n in summary["points"].items():
        if "5" not in by_n:
            continue
        eps, mean, std = _curve(by_n["5"], key)
        ax.errorbar(eps, mean, yerr=std, marker="o", capsize=3, color=_EXP_COLOR[x],
                    label=f"experiment {x}")  # fmt: skip
        if baseline:
            ax.axhline(mean[0], color=_EXP_COLOR[x], linestyle="--", linewidth=0.8)
    ax.set_xlabel("event threshold eps")
    ax.set_ylabel(ylabel)
    ax.set_title(f"N = 5, +-1 std over {summary['seeds']} runs per point")
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


# The thesis' points of Fig. 6.6.5 and Sec. 6.6.6 (rho, whole-run RMSE m).
_THESIS_POINTS = {
    "A": {"ET eps 0.05": (0.30, 0.14), "periodic k = 5": (0.20, 0.24)},
    "B": {"ET eps 0.05": (0.22, 0.13)},
}


_RHO_TICKS = (0.05, 0.1, 0.2, 0.3, 0.5, 1.0)


def _front(ax, by_key: dict, key: str, style: dict, label: str, tags: tuple[str, ...]) -> None:
    """One protocol's points (mean over runs), joined in the order of its parameter; the
    parameter values in `tags` written beside their points."""
    rho = [np.mean(p["rho"]) for p in by_key.values()]
    rmse = [np.mean(p[key]) for p in by_key.values()]
    ax.plot(rho, rmse, label=label, **style)
    for (k, _), x, y in zip(by_key.items(), rho, rmse, strict=True):
        if k in tags:
            ax.annotate(k, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7,
                        color=style["color"])  # fmt: skip


def _pareto(summary: dict) -> Figure:
    """Fig. 6.6.5 and past it: rho against RMSE on experiments A and B, N = 5, for the event
    trigger (every eps) with both paddings of (6.14) and periodic broadcasts, k = 2..20; the
    whole run (what the thesis' RMSE most plausibly is) and in flight."""
    cols = [x for x in summary["hold"] if "5" in summary["points"].get(x, {})]
    fig = Figure(figsize=(5.0 * len(cols), 8.0), layout="constrained")
    axes = fig.subplots(2, len(cols), squeeze=False)
    rows = (
        ("rmse_m", "formation RMSE, whole run [m]"),
        ("rmse_in_flight_m", f"RMSE in flight, t >= {summary['in_flight_from_s']:g} s [m]"),
    )
    for j, x in enumerate(cols):
        fronts = (
            (summary["points"][x]["5"], "ET, dead-reckoned padding (default)",
             {"color": _EXP_COLOR[x], "marker": "o"}, ("0.00", "0.05", "0.30")),
            (summary["hold"][x], "ET, held padding (as printed)",
             {"color": _EXP_COLOR[x], "marker": "s", "linestyle": "--", "mfc": "none"}, ()),
            (summary["periodic"][x], "periodic, k = 2..20",
             {"color": "0.45", "marker": "^", "markersize": 4}, ("2", "5", "10", "20")),
        )  # fmt: skip
        for i, (key, ylabel) in enumerate(rows):
            ax = axes[i, j]
            for by_key, label, style, tags in fronts:
                _front(ax, by_key, key, style, label, tags)
            if i == 0:
                for name, (rho, rmse) in _THESIS_POINTS[x].items():
                    ax.plot(rho, rmse, "*", color="k", markersize=11)
                    ax.annotate(f"thesis {name}", (rho, rmse), textcoords="offset points",
                                xytext=(6, -10), fontsize=7)  # fmt: skip
                ax.set_title(f"experiment {x}, N = 5")
            ax.set_xscale("log")
            ax.set_xlim(0.03, 1.1)  # T_max = 20 steps bounds rho below by about 0.05
            ax.set_xticks(_RHO_TICKS, [f"{t:g}" for t in _RHO_TICKS])
            ax.minorticks_off()
            ax.set_xlabel("communication rate rho")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    return fig


def _periodic(summary: dict) -> Figure:
    a5 = summary["points"]["A"]["5"]
    cases = {"TT": a5["0.00"], "ET eps 0.05": a5["0.05"], "ET eps 0.30": a5["0.30"]}
    cases |= {f"periodic k={k}": p for k, p in summary["periodic"]["A"].items()
              if int(k) in summary["fig_6_6_6_periods"]}  # fmt: skip
    fig = Figure(figsize=(9.0, 4.0), layout="constrained")
    for j, (key, label) in enumerate((("rho", "communication rate rho"),
                                      ("rmse_m", "formation RMSE [m]"))):  # fmt: skip
        ax = fig.add_subplot(1, 2, j + 1)
        means = [np.mean(p[key]) for p in cases.values()]
        stds = [np.std(p[key], ddof=1) if len(p[key]) > 1 else 0.0 for p in cases.values()]
        ax.bar(range(len(cases)), means, yerr=stds, capsize=3,
               color=[TAB10[k] for k in range(len(cases))])  # fmt: skip
        ax.set_xticks(range(len(cases)), list(cases), rotation=30, ha="right")
        ax.set_ylabel(label)
    fig.suptitle("experiment A, N = 5: event trigger vs periodic broadcasts")
    return fig


def _min_distance(summary: dict, series: dict[str, list[float]]) -> Figure:
    fig = Figure(figsize=(8.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    for d in series.values():
        ax.plot(np.arange(len(d)), d, color="tab:blue", alpha=0.35, linewidth=0.8)
    ax.axhline(summary["d_safe_m"], color="tab:red", label=f"d_safe = {summary['d_safe_m']:g} m")
    lowest = min(min(d) for d in series.values()) if series else float("nan")
    ax.set_title(f"experiment C, N = 8, eps = 0.10: {len(series)} runs, closest {lowest:.2f} m")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("min_{i<j} ||p_i - p_j|| per second [m]")
    ax.legend()
    return fig


def _scalability(summary: dict) -> Figure:
    fig = Figure(figsize=(12.0, 4.0), layout="constrained")
    by_n = summary["points"]["A"]
    ns = sorted(int(n) for n in by_n if "0.05" in by_n[n])
    for j, (key, label) in enumerate((("rho", "rho at eps 0.05"),
                                      ("rmse_m", "formation RMSE [m]"))):  # fmt: skip
        ax = fig.add_subplot(1, 3, j + 1)
        mean = [np.mean(by_n[str(n)]["0.05"][key]) for n in ns]
        std = [np.std(by_n[str(n)]["0.05"][key]) for n in ns]
        ax.errorbar(ns, mean, yerr=std, marker="o", capsize=3, label="eps = 0.05")
        if key == "rmse_m":
            base = [np.mean(by_n[str(n)]["0.00"]["rmse_m"]) for n in ns if "0.00" in by_n[str(n)]]
            if len(base) == len(ns):
                ax.plot(ns, base, "s--", color="0.4", label="time-triggered")
        ax.set_xlabel("N")
        ax.set_ylabel(label)
        ax.legend()
    ax = fig.add_subplot(1, 3, 3)
    ax.plot(ns, [np.median(by_n[str(n)]["0.05"]["solve_ms_median"]) for n in ns], "o-",
            label="fully connected")  # fmt: skip
    scale = sorted(summary["scale"].items(), key=lambda kv: int(kv[0]))
    if scale:
        ax.plot([int(n) for n, _ in scale], [p["solve_ms_median"] for _, p in scale], "s-",
                label="pruned (<= 8 neighbours)")  # fmt: skip
    ax.set_xscale("log", base=2)
    ax.set_xlabel("N")
    ax.set_ylabel("median solve per agent [ms]")
    ax.legend()
    fig.suptitle("experiment A: scalability")
    return fig


def save_study_figures(summary: dict, series: dict[str, list[float]], out_dir: Path) -> None:
    save_figures(
        {
            "rho_vs_eps.png": lambda: _versus_eps(summary, "rho", "communication rate rho", False),
            "rmse_vs_eps.png": lambda: _versus_eps(summary, "rmse_m", "formation RMSE [m]", True),
            "pareto.png": lambda: _pareto(summary),
            "periodic.png": lambda: _periodic(summary),
            "min_distance_runs.png": lambda: _min_distance(summary, series),
            "scalability.png": lambda: _scalability(summary),
        },
        out_dir,
    )
