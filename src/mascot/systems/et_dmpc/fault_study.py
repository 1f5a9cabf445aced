"""`mascot reproduce faults`: the event-triggered DMPC on a faulty network (issue 21).

Experiment A, N = 5, eps = 0.05, every plan copy lost with probability p in {0, 0.1, 0.2, 0.3,
0.5} and delivered one control step late (100 ms; the thesis' 10 Hz loop has no finer step),
10 seeds per point: rho, the formation RMSE against the perfect network's, the closest
approach, the leader's tracking. The channel is the one every run has (`comm.*`): the same
draws for the same seed whether the agents run in one process or as processes over Zenoh
(`mascot launch`, tested equal), so the study runs in one process.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from mascot.plots.files import TAB10, save_figures
from mascot.specs.study import Reproduction, Run, seed_runs, stat

__all__ = ["FAULTS", "fault_runs", "fault_summary", "render_faults"]

LOSSES = (0.0, 0.1, 0.2, 0.3, 0.5)
DELAY_STEPS = 1
EPS = 0.05


def fault_runs(*, quick: bool = False) -> list[Run]:
    k = 2 if quick else 10
    runs = [
        Run(f"loss{p:.1f}_seed{s}", "ch6_expA_n5",
            (f"comm.loss={p}", f"comm.delay_steps={DELAY_STEPS}", f"comm.epsilon={EPS}",
             f"seed={s}"))
        for p in LOSSES for s in range(k)
    ]  # fmt: skip
    runs += [
        Run(f"perfect_seed{s}", "ch6_expA_n5", (f"comm.epsilon={EPS}", f"seed={s}"))
        for s in range(k)
    ]
    return runs


def _figure(s: dict) -> Figure:
    fig = Figure(figsize=(11, 3.6), layout="constrained")
    axes = fig.subplots(1, 3)
    loss = np.array([float(p) for p in s["points"]])
    for ax, key, label in zip(
        axes,
        ("rmse_m", "rho", "d_min_m"),
        ("formation RMSE (m)", "communication rate rho", "closest approach (m)"),
        strict=True,
    ):
        values = [s["points"][p][key] for p in s["points"]]
        if key == "d_min_m":
            ax.plot(loss, [min(v) for v in values], "o-", color=TAB10[0], label="lowest")
            ax.axhline(s["d_safe_m"], color="red", linestyle="--", label="d_safe")
            ax.legend(fontsize=8)
        else:
            mean = [np.mean(v) for v in values]
            std = [np.std(v, ddof=1) if len(v) > 1 else 0.0 for v in values]
            ax.errorbar(loss, mean, yerr=std, marker="o", capsize=3, color=TAB10[0])
            if key == "rmse_m":
                ax.axhline(np.mean(s["perfect"]["rmse_m"]), color="0.4", linestyle="--",
                           label="perfect network")  # fmt: skip
                ax.legend(fontsize=8)
        if key == "rho":
            ax.set_ylim(0.0, 1.0)  # the share of steps that broadcast, of all of them
        ax.set_xlabel("loss probability per copy")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    fig.suptitle(
        f"experiment A, N = 5, eps = {EPS}, every copy {DELAY_STEPS} step late, "
        f"{s['seeds']} seeds per point"
    )
    return fig


def fault_summary(results: dict[str, dict], out_dir: Path) -> dict:
    def point(runs: list[dict]) -> dict:
        return {
            "rho": [m["comm_rate_rho"] for m in runs],
            "rmse_m": [m["formation_rmse_m"] for m in runs],
            "d_min_m": [m["min_distance_m"] for m in runs],
            "leader_rmse_m": [m["leader_tracking_rmse_m"] for m in runs],
            "lost": [m["messages_lost"]["total"] for m in runs],
        }

    points = {f"{p:.1f}": point(seed_runs(results, f"loss{p:.1f}")) for p in LOSSES}
    perfect = point(seed_runs(results, "perfect"))
    d_safe = next(iter(results.values()))["safety_distance_m"]
    summary = {"seeds": len(perfect["rho"]), "points": points, "perfect": perfect,
               "d_safe_m": d_safe}  # fmt: skip
    save_figures({"faults.png": lambda: _figure(summary)}, out_dir)
    return summary


def render_faults(s: dict) -> dict[str, str]:
    base = float(np.mean(s["perfect"]["rmse_m"]))
    rows = [
        f"Experiment A, N = 5, eps = {EPS}: every plan copy lost with probability p and "
        f"delivered {DELAY_STEPS} control step (100 ms) late, {s['seeds']} seeds per point "
        f"(`faults.png`); the perfect network's RMSE is {base:.3f} m:",
        "",
        "| loss p | copies lost | rho | formation RMSE (m) | vs perfect | closest approach (m) "
        "| leader tracking RMSE, largest (m) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    lowest = min(min(p["d_min_m"]) for p in s["points"].values())
    for p, v in s["points"].items():
        rmse = float(np.mean(v["rmse_m"]))
        rows.append(
            f"| {p} | {np.mean(v['lost']):.0f} | {stat(v['rho'])} | {stat(v['rmse_m'], 3)} | "
            f"{100 * (rmse / base - 1):+.1f}% | {min(v['d_min_m']):.3f} | "
            f"{max(v['leader_rmse_m']):.3f} |"
        )
    rows += ["", f"- Closest approach over every faulty run: {lowest:.3f} m "
             f"(d_safe = {s['d_safe_m']:g} m)."]  # fmt: skip
    return {"sweep": "\n".join(rows)}


FAULTS = Reproduction(
    title="The event-triggered DMPC on a faulty network (`mascot reproduce faults`)",
    runs=fault_runs,
    summarise=fault_summary,
    render=render_faults,
    figures=("faults.png",),
    docs_figures={"faults.png": "faults_loss_sweep.png"},
)
