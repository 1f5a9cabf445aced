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


def _pareto(summary: dict) -> Figure:
    fig = Figure(figsize=(7.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    ax.axvspan(0.2, 0.3, color="0.9", label="knee region of Fig. 6.6.5")
    for x, by_n in summary["points"].items():
        if "5" not in by_n:
            continue
        _, rho, _ = _curve(by_n["5"], "rho")
        _, rmse, _ = _curve(by_n["5"], "rmse_m")
        ax.plot(rho, rmse / rmse[0], "o-", color=_EXP_COLOR[x], label=f"experiment {x}")
    ax.set_xlabel("communication rate rho")
    ax.set_ylabel("RMSE / time-triggered RMSE")
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def _periodic(summary: dict) -> Figure:
    a5 = summary["points"]["A"]["5"]
    cases = {"TT": a5["0.00"], "ET eps 0.05": a5["0.05"], "ET eps 0.30": a5["0.30"]}
    cases |= {f"periodic k={k}": p for k, p in summary["periodic"].items()}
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
