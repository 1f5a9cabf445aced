"""`mascot reproduce ch7`: the grid formation's claims, the corner rules, the rendezvous, and the
comparison with ch. 4 (Figs. 7.4.1-7.4.6), over bandwidth seeds."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mascot.scenarios.comparison_schema import ComparisonFile
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.scenarios.loading import read_toml, validate
from mascot.specs.study import (
    Reproduction,
    Run,
    loss_runs,
    loss_summary,
    loss_table,
    over_seeds,
    stat,
)

__all__ = ["CH7", "ch7_runs", "ch7_summary", "render_ch7"]

RULES = ("blend", "thesis")
SPEEDS = (0.3, 0.4, 0.5)
COMPARISON = EXPERIMENTS_DIR / "ch7_vs_ch4_n9.toml"


def _comparison_runs() -> list[tuple[str, str, str, tuple[str, ...]]]:
    """(label, run label, scenario stem, overrides) of each run of the shipped comparison."""
    spec = validate(ComparisonFile, read_toml(COMPARISON, "comparison file"))
    return [(r.label, f"compare{k}", Path(r.scenario).stem, tuple(r.set))
            for k, r in enumerate(spec.runs)]  # fmt: skip


def ch7_runs(*, quick: bool = False) -> list[Run]:
    """The shipped mission; corner rule x leader speed; random-start rendezvous; every run of
    the shipped comparison (grid, grid with the thesis' corner rule, NMPC) on the same ground;
    beyond the thesis, the shipped mission at every channel loss of `LOSSES`. Seeds 0..4 (0
    and 1 with --quick)."""
    seeds = range(2 if quick else 5)
    runs = [Run("mission", "ch7_grid_n9", keep_folder=True)]
    runs += [
        Run(f"{rule}_v{v:.1f}_seed{s}", "ch7_grid_n9",
            (f"seed={s}", f"grid.corner_rule={rule}", f"path.speed_mps={v}"))
        for rule in RULES for v in SPEEDS for s in seeds
    ]  # fmt: skip
    runs += [
        Run(f"rendezvous_seed{s}", "ch7_grid_n9",
            (f"seed={s}", "grid.start=random", "simulation.max_time_s=1"))
        for s in seeds
    ]  # fmt: skip
    runs += [
        Run(f"{name}_seed{s}", stem, (*sets, f"seed={s}"), keep_folder=s == 0)
        for _, name, stem, sets in _comparison_runs() for s in seeds
    ]  # fmt: skip
    return runs + loss_runs("ch7_grid_n9", seeds)


def ch7_summary(results: dict[str, dict], out_dir: Path) -> dict:
    """The study's numbers, and Figs. 7.4.5/7.4.6 from the seed-0 comparison runs."""
    from mascot.plots.comparison import comparison_figures
    from mascot.swarm.trace import SwarmTrace

    loss = loss_summary(results, ("covered_area_in_target_m2", "coverage_gap_time_s"))
    results = {k: m for k, m in results.items() if not k.startswith("loss")}  # the thesis' runs
    m = results["mission"]
    corner_keys = {
        "gap_time_s": "coverage_gap_time_s",
        "area_in_target_m2": "covered_area_in_target_m2",
        "circularity_mean": "circularity_mean",
    }
    corner = {
        rule: {
            f"{v:.1f}": {
                "predicted_lag_m": results[f"{rule}_v{v:.1f}_seed0"]["predicted_pursuit_lag_m"],
                **{k: over_seeds(results, f"{rule}_v{v:.1f}", m) for k, m in corner_keys.items()},
            }
            for v in SPEEDS
        }
        for rule in RULES
    }
    rv = over_seeds(results, "rendezvous", "rendezvous")
    strategies = {}
    for label, name, _, _ in _comparison_runs():
        strategies[label] = {
            key: over_seeds(results, name, key)
            for key in ("covered_area_in_target_m2", "covered_area_m2", "circularity_mean",
                        "coverage_gap_time_s", "mission_time_s", "min_distance_m")
        }  # fmt: skip
    labels = list(strategies)
    base = labels[-1]  # the comparison file lists the ch. 4 NMPC last
    ratios = {
        label: {
            "area_in_target_ratio": list(
                np.divide(
                    strategies[label]["covered_area_in_target_m2"],
                    strategies[base]["covered_area_in_target_m2"],
                )  # fmt: skip
            ),
            "circularity_difference": list(
                np.subtract(
                    strategies[label]["circularity_mean"], strategies[base]["circularity_mean"]
                )  # fmt: skip
            ),
        }
        for label in labels[:-1]
    }
    # Every kept run's trace read as what the figures need of it, whichever its strategy.
    loaded = {
        label: SwarmTrace.read(out_dir / f"{name}_seed0" / "trace.npz")
        for label, name, _, _ in _comparison_runs()
    }
    comparison_figures(loaded, out_dir, sample_s=0.1)
    return {
        "seeds": len(rv),
        "mission": {
            k: m[k]
            for k in (
                "mission_complete",
                "mission_time_s",
                "covered_area_m2",
                "covered_area_in_target_m2",
                "circularity_mean",
                "detachment_events",
                "coverage_gap_time_s",
                "max_speed_mps",
                "velocity_bound_mps",
                "leader_path_error_rmse_m",
                "leader_path_error_max_m",
                "min_distance_m",
                "safety_distance_m",
            )
        },  # fmt: skip
        "mission_steps": round(m["mission_time_s"] / 0.01),
        "altitude_rmse_m": m["reference_tracking_rmse_m"]["z"],
        "corner_rule": corner,
        "rendezvous": {
            "converged": sum(r["converged"] for r in rv),
            "time_s": [r["time_s"] for r in rv],
            "total_distance_m": [r["total_distance_m"] for r in rv],
            "min_distance_m": min(r["min_distance_m"] for r in rv),
        },
        "strategies": strategies,
        "versus": {"base": base, "ratios": ratios},
        "min_distance_m": min(
            min(m["min_distance_m"] for k, m in results.items() if "rendezvous" not in k),
            min(r["min_distance_m"] for r in rv),
        ),
        "loss": loss,
    }


def render_ch7(s: dict) -> dict[str, str]:
    """Markdown blocks of the ch. 7 study, from its summary alone."""
    m = s["mission"]
    v = m["max_speed_mps"]
    mission = [
        f"Shipped mission (`experiments/ch7_grid_n9.toml`, seed 0): complete "
        f"{m['mission_complete']} in {m['mission_time_s']:.1f} s; "
        f"{m['detachment_events']} detachments in {s['mission_steps']:,} control steps "
        f"(union of footprints disconnected or with a hole, tested every 10 ms); max |v| per "
        f"axis x {v['x']:.3f}, y {v['y']:.3f}, z {v['z']:.3f} m/s (M = {m['velocity_bound_mps']:g} "
        f"m/s); leader cross-track RMSE {m['leader_path_error_rmse_m']:.3f} m (max "
        f"{m['leader_path_error_max_m']:.3f} m); altitude tracking RMSE "
        f"{s['altitude_rmse_m']:.3f} m; "
        f"covered area {m['covered_area_in_target_m2']:,.0f} m² inside the target "
        f"({m['covered_area_m2']:,.0f} m² in all); smallest distance between two agents "
        f"{m['min_distance_m']:.2f} m (safety distance {m['safety_distance_m']:g} m).",
    ]
    corner = [
        f"Corner rule and leader speed vs detachments (gamma = 2 m, {s['seeds']} seeds):",
        "",
        "| corner rule | leader speed (m/s) | predicted lag (m) | runs with a gap | gap time (s) "
        "| covered area in target (m²) | mean CP |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for rule, speeds in s["corner_rule"].items():
        for speed, c in speeds.items():
            gaps = c["gap_time_s"]
            corner.append(
                f"| {rule} | {speed} | {c['predicted_lag_m']:.2f} | "
                f"{sum(g > 0 for g in gaps)} of {len(gaps)} | {stat(gaps)} | "
                f"{stat(c['area_in_target_m2'], 0)} | {stat(c['circularity_mean'])} |"
            )
    r = s["rendezvous"]
    rendezvous = [
        f"Rendezvous from random starts (beyond the thesis, {s['seeds']} seeds): "
        f"{r['converged']} of {len(r['time_s'])} converged in {stat(r['time_s'], 1)} s, "
        f"{stat(r['total_distance_m'], 0)} m flown in all; smallest distance between two agents "
        f"{r['min_distance_m']:.2f} m (safety distance {s['mission']['safety_distance_m']:g} m).",
    ]
    versus = [
        f"Same path, leader speed, bandwidth field and altitude range, N = 9, {s['seeds']} seeds "
        "(`mascot compare experiments/ch7_vs_ch4_n9.toml` for one):",
        "",
        "| strategy | covered area in the 160 x 100 m target (m²) | covered area in all (m²) "
        "| mean CP (7.39) | gap time (s) | mission time (s) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for label, st in s["strategies"].items():
        versus.append(
            f"| {label} | {stat(st['covered_area_in_target_m2'], 0)} | "
            f"{stat(st['covered_area_m2'], 0)} | {stat(st['circularity_mean'])} | "
            f"{stat(st['coverage_gap_time_s'])} | {stat(st['mission_time_s'], 1)} |"
        )
    base = s["versus"]["base"]
    versus.append("")
    for label, q in s["versus"]["ratios"].items():
        area, cp = q["area_in_target_ratio"], q["circularity_difference"]
        versus.append(
            f"- {label} / {base}, area in the target: {stat(area)} (larger on "
            f"{sum(a > 1 for a in area)} of {len(area)} seeds); mean CP difference {stat(cp)} "
            f"(higher on {sum(c > 0 for c in cp)} of {len(cp)} seeds)."
        )
    lost = loss_table(
        s["loss"],
        {
            "covered_area_in_target_m2": ("covered area in the target (m²)", 0),
            "coverage_gap_time_s": ("gap time (s)", 2),
        },
        "Beyond the thesis: the shipped grid mission on a lossy channel (`comm.loss`), 5 "
        "bandwidth seeds per loss; an agent whose neighbour's state is missing takes the last "
        "one, dead-reckoned at its velocity (`docs/architecture.md`).",
    )
    return {
        "loss": lost,
        "mission": "\n".join(mission),
        "corner_rule": "\n".join(corner),
        "rendezvous": "\n".join(rendezvous),
        "versus": "\n".join(versus),
    }


CH7 = Reproduction(
    title="Thesis ch. 7 reproduced (`mascot reproduce ch7`)",
    runs=ch7_runs,
    summarise=ch7_summary,
    render=render_ch7,
    figures=("coverage_comparison.png", "circularity_comparison.png"),
    docs_figures={
        "coverage_comparison.png": "ch7_vs_ch4_coverage.png",
        "circularity_comparison.png": "ch7_vs_ch4_circularity.png",
        "mission/coverage_trajectories.png": "ch7_grid_n9_coverage.png",
    },
)
