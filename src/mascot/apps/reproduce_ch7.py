"""`mascot reproduce ch7`: the grid formation's claims, the corner rules, the rendezvous, and the
comparison with ch. 4 (Figs. 7.4.1-7.4.6), over bandwidth seeds."""

from __future__ import annotations

from pathlib import Path

from mascot.apps.reproduce import Run, _stat
from mascot.scenarios.comparison_schema import ComparisonFile
from mascot.scenarios.loading import read_toml, validate
from mascot.scenarios.registry import EXPERIMENTS_DIR

__all__ = ["ch7_report", "ch7_runs"]

RULES = ("blend", "thesis")
SPEEDS = (0.3, 0.4, 0.5)
COMPARISON = EXPERIMENTS_DIR / "ch7_vs_ch4_n9.toml"


def _comparison_runs() -> list[tuple[str, str, tuple[str, ...]]]:
    """(label, scenario stem, overrides) of each run of the shipped comparison file."""
    spec = validate(ComparisonFile, read_toml(COMPARISON, "comparison file"))
    return [(r.label, Path(r.scenario).stem, tuple(r.set)) for r in spec.runs]


def ch7_runs(*, quick: bool = False) -> list[Run]:
    """The shipped mission; corner rule x leader speed; random-start rendezvous; grid vs
    NMPC on the same ground. Seeds 0..4 (0 and 1 with --quick)."""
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
        Run(f"compare_{stem}_seed{s}", stem, (*sets, f"seed={s}"), keep_folder=s == 0)
        for _, stem, sets in _comparison_runs() for s in seeds
    ]  # fmt: skip
    return runs


def ch7_report(results: dict[str, dict], out_dir: Path) -> Path:
    from mascot.apps.compare import comparison_figures
    from mascot.apps.pipeline import read_run

    seeds = sorted({int(k.rsplit("seed", 1)[1]) for k in results if "seed" in k})
    m = results["mission"]
    lines = [
        "# Thesis ch. 7 reproduced",
        "",
        f"Command: `mascot reproduce ch7`; bandwidth seeds {seeds[0]}..{seeds[-1]}.",
        "",
        "## The shipped mission (`experiments/ch7_grid_n9.toml`, seed 0)",
        "",
        f"- mission complete: {m['mission_complete']} in {m['mission_time_s']:.1f} s; "
        f"covered area {m['covered_area_m2']:.0f} m²; mean circularity "
        f"{m['circularity_mean']:.3f}",
        f"- detachments (union of footprints disconnected or with a hole, every 10 ms step): "
        f"{m['detachment_events']} events, {m['coverage_gap_time_s']:.2f} s",
        f"- max |v| per axis: x {m['max_speed_mps']['x']:.3f}, y {m['max_speed_mps']['y']:.3f}, "
        f"z {m['max_speed_mps']['z']:.3f} m/s (M = {m['velocity_bound_mps']:g} m/s)",
        f"- leader cross-track error: RMSE {m['leader_path_error_rmse_m']:.3f} m, "
        f"max {m['leader_path_error_max_m']:.3f} m",
        f"- altitude tracking RMSE {m['reference_tracking_rmse_m']['z']:.3f} m; "
        f"min distance {m['min_distance_m']:.2f} m (safety {m['safety_distance_m']:g} m)",
        "",
        "Figures: `mission/coverage_trajectories.png` (Fig. 7.4.1), "
        "`mission/altitude_tracking.png` (7.4.2), `mission/control_inputs.png` (7.4.3), "
        "`mission/leader_velocity.png` (7.4.4).",
        "",
        "## Corner rule and leader speed vs detachments (gamma = 2 m)",
        "",
        "The thesis' rule switches between (7.11)/(7.12) and (7.13)/(7.14) abruptly; `blend`",
        "slides between them (docs/thesis-notes.md). The predicted pursuit lag is the steady",
        "distance a follower trails a neighbour moving at the leader's speed.",
        "",
        "| corner rule | leader speed (m/s) | predicted lag (m) | runs with a gap | "
        "gap time (s) | covered area (m²) | mean CP |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for rule in RULES:
        for v in SPEEDS:
            rs = [results[f"{rule}_v{v:.1f}_seed{s}"] for s in seeds]
            gaps = [r["coverage_gap_time_s"] for r in rs]
            lines.append(
                f"| {rule} | {v:.1f} | {rs[0]['predicted_pursuit_lag_m']:.2f} | "
                f"{sum(g > 0 for g in gaps)} of {len(rs)} | {_stat(gaps)} | "
                f"{_stat([r['covered_area_m2'] for r in rs], 0)} | "
                f"{_stat([r['circularity_mean'] for r in rs])} |"
            )
    rv = [results[f"rendezvous_seed{s}"]["rendezvous"] for s in seeds]
    lines += [
        "",
        "## Rendezvous from random starts (beyond the thesis)",
        "",
        "Nine agents drawn in a 60 m box, at least 6 m apart, assigned to the cells by optimal",
        "transport and flown along synchronised lines with the bounded controller.",
        "",
        f"- converged: {sum(r['converged'] for r in rv)} of {len(rv)}",
        f"- rendezvous time: {_stat([r['time_s'] for r in rv], 1)} s; total distance flown: "
        f"{_stat([r['total_distance_m'] for r in rv], 0)} m",
        f"- smallest distance between two agents: {min(r['min_distance_m'] for r in rv):.2f} m "
        f"(safety distance {m['safety_distance_m']:g} m)",
        "",
        "## Grid formation vs ch. 4 NMPC on the same ground (Sec. 7.4.3, N = 9)",
        "",
        "`experiments/ch7_vs_ch4_n9.toml`: same path, leader speed, bandwidth field and "
        "altitude range.",
        "",
        "| strategy | covered area (m²) | mean CP | gap time (s) | mission time (s) |",
        "| --- | --- | --- | --- | --- |",
    ]
    per = {}
    for label, stem, _ in _comparison_runs():
        rs = [results[f"compare_{stem}_seed{s}"] for s in seeds]
        per[label] = rs
        lines.append(
            f"| {label} | {_stat([r['covered_area_m2'] for r in rs], 0)} | "
            f"{_stat([r['circularity_mean'] for r in rs])} | "
            f"{_stat([r['coverage_gap_time_s'] for r in rs])} | "
            f"{_stat([r['mission_time_s'] for r in rs], 1)} |"
        )
    (a_label, a), (b_label, b) = list(per.items())[:2]
    area = [x["covered_area_m2"] / y["covered_area_m2"] for x, y in zip(a, b, strict=True)]
    cp = [x["circularity_mean"] - y["circularity_mean"] for x, y in zip(a, b, strict=True)]
    lines += [
        "",
        f"{a_label} / {b_label} covered area: {_stat(area)} (larger on "
        f"{sum(r > 1 for r in area)} of {len(area)} seeds); mean CP difference "
        f"{_stat(cp)} (higher on {sum(c > 0 for c in cp)} of {len(cp)} seeds).",
        "",
        "![coverage](coverage_comparison.png)",
        "",
        "![circularity](circularity_comparison.png)",
        "",
    ]
    loaded = {
        label: read_run(out_dir / f"compare_{stem}_seed0")[1]
        for label, stem, _ in _comparison_runs()
    }
    comparison_figures(loaded, out_dir, sample_s=0.1)
    report = out_dir / "report.md"
    report.write_text("\n".join(lines))
    return report
