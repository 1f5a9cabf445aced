"""The ch. 4 studies of `mascot reproduce`: Tables 4.2 and 4.3, the leader-speed study, the
safety filter and message loss (`ch4`); the RTI closed loop against the converged one
(`ch4-backends`)."""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np
from scipy import stats

from mascot.specs.study import Reproduction, Run, loss_runs, loss_summary, loss_table, over_seeds

__all__ = ["BACKENDS", "CH4", "ch4_runs", "ch4_summary", "render_ch4"]

PATHS = ("sine", "road", "semicircle")
SIZES = (3, 5, 6)
SPEEDS = (0.7, 0.8, 0.95)
THESIS_TABLE_4_2 = {
    "sine": (1.0, 1.19, 1.37),
    "road": (1.0, 1.17, 1.28),
    "semicircle": (1.0, 1.26, 1.36),
}
THESIS_TABLE_4_3 = {
    "sine": (0.94, 0.87, 0.91),
    "road": (0.90, 0.85, 0.83),
    "semicircle": (0.91, 0.87, 0.88),
}
THESIS_SPEED_ETA = (0.90, 0.86, 0.82)
_NO_FILTER = "safety.filter=false"
LOSS_HEADLINE = ("efficiency_eta", "covered_area_m2")


def ch4_runs(*, quick: bool = False) -> list[Run]:
    """Tables 4.2/4.3 (3 paths x N in {3, 5, 6}) over seeds 0..4, each also without the
    safety filter; the leader-speed study (N = 5, sine) over seeds 0..9. --quick: one seed.

    The thesis ran one bandwidth draw per case; the trends here are averaged over seeds so
    they do not hinge on a single random field. Beyond the thesis: the N = 5 sine mission at
    every channel loss of `LOSSES`, seeds 0..4.
    """
    seeds = range(1 if quick else 5)
    runs = [
        Run(f"{path}_n{n}_seed{s}", f"ch4_{path}_n{n}", (f"seed={s}",), keep_folder=s == 0)
        for path in PATHS
        for n in SIZES
        for s in seeds
    ]
    runs += [
        Run(f"{path}_n{n}_nofilter_seed{s}", f"ch4_{path}_n{n}", (f"seed={s}", _NO_FILTER))
        for path in PATHS
        for n in SIZES
        for s in seeds
    ]
    runs += [
        Run(f"speed{v:.2f}_seed{s}", "ch4_sine_n5", (f"seed={s}", f"nmpc.leader_uxy_max_mps={v}"))
        for v in SPEEDS
        for s in range(1 if quick else 10)
    ]
    return runs + loss_runs("ch4_sine_n5", seeds)


def _ms(values) -> dict:
    a = np.asarray(values, dtype=float)
    return {"mean": float(a.mean()), "std": float(a.std(ddof=1)) if len(a) > 1 else 0.0,
            "n": len(a)}  # fmt: skip


def _paired(a: list[float], b: list[float]) -> dict:
    """Mean of a - b over paired seeds, its 95 % t interval, and on how many seeds a > b."""
    d = np.asarray(a) - np.asarray(b)
    half = (
        float(stats.t.ppf(0.975, len(d) - 1) * d.std(ddof=1) / np.sqrt(len(d)))
        if len(d) > 1
        else None
    )
    return {
        "mean": float(d.mean()),
        "ci95": None if half is None else [float(d.mean() - half), float(d.mean() + half)],
        "higher_on": int(np.sum(d > 0)),
        "n": len(d),
    }


def ch4_summary(results: dict[str, dict], out_dir: Path) -> dict:
    """The study's numbers (what the blocks print) and the summary figure."""
    from mascot.plots.coverage import plot_ch4_summary

    loss = loss_summary(results, LOSS_HEADLINE)
    results = {k: m for k, m in results.items() if not k.startswith("loss")}  # the thesis' runs
    series = partial(over_seeds, results)  # series(label prefix, metrics key)

    area, norm, eta, eta_off = {}, {}, {}, {}
    for p in PATHS:
        a = {n: np.array(series(f"{p}_n{n}", "covered_area_m2")) for n in SIZES}
        area[p] = float(a[3].mean())
        norm[p] = {f"n{n}": _ms(a[n] / a[3]) for n in SIZES}  # per seed: same field
        eta[p] = {f"n{n}": _ms(series(f"{p}_n{n}", "efficiency_eta")) for n in SIZES}
        eta_off[p] = {f"n{n}": _ms(series(f"{p}_n{n}_nofilter", "efficiency_eta")) for n in SIZES}
    speed = {f"{v:.2f}": series(f"speed{v:.2f}", "efficiency_eta") for v in SPEEDS}
    keys = list(speed)
    paired = {f"{a}-{b}": _paired(speed[a], speed[b])
              for i, a in enumerate(keys) for b in keys[i + 1:]}  # fmt: skip
    pairs = [(f"{p}_n{n}", f"{p}_n{n}_nofilter") for p in PATHS for n in SIZES]
    paired_on = [e for on, _ in pairs for e in series(on, "efficiency_eta")]
    paired_off = [e for _, off in pairs for e in series(off, "efficiency_eta")]
    with_filter = [m for k, m in results.items() if "nofilter" not in k]
    without = [m for k, m in results.items() if "nofilter" in k]
    d_min = min(m["min_distance_m"] for m in with_filter)
    summary = {
        "seeds": len(series("sine_n3", "efficiency_eta")),
        "table_4_2_normalised_area": norm,
        "area_n3_m2": area,
        "table_4_3_efficiency_eta": eta,
        "speed_study_efficiency_eta": {v: _ms(e) for v, e in speed.items()},
        "speed_study_paired_difference": paired,
        "safety": {
            "safety_distance_m": with_filter[0]["safety_distance_m"],
            "min_distance_m": d_min,
            "min_distance_without_filter_m": min(m["min_distance_m"] for m in without),
            "runs_below_safety_distance_without_filter": sum(
                m["min_distance_m"] < m["safety_distance_m"] for m in without
            ),
            "runs_without_filter": len(without),
            "filter_active_fraction_mean": float(
                np.mean([m["safety_filter_active_fraction"] for m in with_filter])
            ),
            "efficiency_eta_without_filter": eta_off,
            "efficiency_eta_change": _paired(paired_on, paired_off),
        },
        "invariants": {
            "runs": len(results),
            "solver_failures": sum(m["solver_failures"] for m in results.values()),
            "solver_calls": sum(m["solver_calls"] for m in results.values()),
            "missions_completed": sum(m["mission_complete"] for m in results.values()),
            "altitude_rmse_after_transient_worst_m": max(
                max(m["altitude_rmse_after_transient_m"]["per_agent"]) for m in with_filter
            ),
        },
        "loss": loss,
    }
    fig = plot_ch4_summary(
        sizes=SIZES,
        norm_area={p: [norm[p][f"n{n}"]["mean"] for n in SIZES] for p in PATHS},
        thesis_area=THESIS_TABLE_4_2,
        speeds=SPEEDS,
        speed_eta=[(s["mean"], s["std"]) for s in summary["speed_study_efficiency_eta"].values()],
        thesis_speed_eta=THESIS_SPEED_ETA,
    )
    fig.savefig(out_dir / "ch4_summary.png", dpi=130)
    return summary


def _cell(ms: dict, digits: int = 2) -> str:
    mean = f"{ms['mean']:.{digits}f}"
    return mean if ms["n"] == 1 else f"{mean} ± {ms['std']:.{digits}f}"


def render_ch4(s: dict) -> dict[str, str]:
    """Markdown blocks of the ch. 4 study, from its summary alone."""
    seeds = s["seeds"]
    t42 = [
        f"Table 4.2, covered area normalised by N = 3 on the same bandwidth field (mean ± std "
        f"over {seeds} seeds; ours \\| thesis):",
        "",
        "| path | N = 5 | N = 6 | area N = 3 (m²) |",
        "| --- | --- | --- | --- |",
    ]
    for p in PATHS:
        cells = [f"{_cell(s['table_4_2_normalised_area'][p][f'n{n}'])} \\| {t:.2f}"
                 for n, t in zip(SIZES[1:], THESIS_TABLE_4_2[p][1:], strict=True)]  # fmt: skip
        t42.append(f"| {p} | {' | '.join(cells)} | {s['area_n3_m2'][p]:.0f} |")
    t43 = [
        f"Table 4.3, efficiency eta = 1 - T_S / T_tot (4.20) ({seeds} seeds; ours \\| thesis):",
        "",
        "| path | N = 3 | N = 5 | N = 6 |",
        "| --- | --- | --- | --- |",
    ]
    for p in PATHS:
        cells = [f"{_cell(s['table_4_3_efficiency_eta'][p][f'n{n}'])} \\| {t:.2f}"
                 for n, t in zip(SIZES, THESIS_TABLE_4_3[p], strict=True)]  # fmt: skip
        t43.append(f"| {p} | {' | '.join(cells)} |")
    speed = s["speed_study_efficiency_eta"]
    n_speed = next(iter(speed.values()))["n"]
    sp = [
        f"Leader speed limit vs efficiency, N = 5, sine path, {n_speed} seeds (ours \\| thesis):",
        "",
        "| leader u_xy,max (m/s) | eta |",
        "| --- | --- |",
    ]
    for (v, e), t in zip(speed.items(), THESIS_SPEED_ETA, strict=True):
        sp.append(f"| {v} | {_cell(e)} \\| {t:.2f} |")
    sp += ["", "Paired over the same seeds (bandwidth fields):", ""]
    for pair, d in s["speed_study_paired_difference"].items():
        a, b = pair.split("-")
        ci = (
            ""
            if d["ci95"] is None
            else f", 95 % interval [{d['ci95'][0]:+.3f}, {d['ci95'][1]:+.3f}]"
        )
        sp.append(f"- eta({a}) - eta({b}) = {d['mean']:+.3f}{ci}; higher on {d['higher_on']} "
                  f"of {d['n']} seeds")  # fmt: skip
    sf = s["safety"]
    off = sf["efficiency_eta_without_filter"]
    cost = sf["efficiency_eta_change"]
    margin_mm = 1000 * (sf["min_distance_m"] - sf["safety_distance_m"])
    safety = [
        f"Safety distance 2 R_safe = {sf['safety_distance_m']:.1f} m (4.5). With the safety "
        f"filter (every agent, leader included): smallest distance in any run "
        f"{sf['min_distance_m']:.4f} m ({margin_mm:+.2f} mm from it); "
        f"the filter changed {100 * sf['filter_active_fraction_mean']:.1f} % of the commands. "
        f"Without it (the thesis' design): {sf['min_distance_without_filter_m']:.3f} m, "
        f"{sf['runs_below_safety_distance_without_filter']} of {sf['runs_without_filter']} "
        "runs below the distance.",
        "",
        f"What the filter costs in efficiency, paired over the {cost['n']} runs of Tables 4.2/4.3: "
        f"eta with - without = {cost['mean']:+.3f}, 95 % interval [{cost['ci95'][0]:+.3f}, "
        f"{cost['ci95'][1]:+.3f}]; higher with the filter on {cost['higher_on']} of {cost['n']}.",
        "",
        "Efficiency eta with the filter \\| without it:",
        "",
        "| path | N = 3 | N = 5 | N = 6 |",
        "| --- | --- | --- | --- |",
    ]
    for p in PATHS:
        cells = [f"{_cell(s['table_4_3_efficiency_eta'][p][f'n{n}'])} \\| {_cell(off[p][f'n{n}'])}"
                 for n in SIZES]  # fmt: skip
        safety.append(f"| {p} | {' | '.join(cells)} |")
    inv = s["invariants"]
    invariants = [
        f"Over all {inv['runs']} runs: {inv['solver_failures']} solver failures in "
        f"{inv['solver_calls']:,} solves; {inv['missions_completed']} of {inv['runs']} missions "
        f"completed; worst agent's altitude RMSE after the 60 s transient "
        f"{inv['altitude_rmse_after_transient_worst_m']:.3f} m.",
    ]
    lost = loss_table(
        s["loss"],
        {"efficiency_eta": ("eta", 2), "covered_area_m2": ("covered area (m²)", 0)},
        "Beyond the thesis: the N = 5 sine mission on a lossy channel (`comm.loss`: each copy "
        "of a message lost independently), 5 bandwidth seeds per loss; the agents decide with "
        "the newest message they have (`docs/architecture.md`). The safety filter assumes exact "
        "states: the last column counts the runs in which it never had to estimate one.",
    )
    return {
        "loss": lost,
        "table_4_2": "\n".join(t42),
        "table_4_3": "\n".join(t43),
        "speed": "\n".join(sp),
        "safety": "\n".join(safety),
        "invariants": "\n".join(invariants),
    }


CH4 = Reproduction(
    title="Thesis ch. 4 reproduced (`mascot reproduce ch4`)",
    runs=ch4_runs,
    summarise=ch4_summary,
    render=render_ch4,
    figures=("ch4_summary.png",),
    docs_figures={
        "ch4_summary.png": "ch4_summary.png",
        "sine_n5_seed0/trajectories_3d.png": "ch4_sine_n5_trajectories_3d.png",
        "sine_n5_seed0/fov_snapshots.png": "ch4_sine_n5_fov_snapshots.png",
    },
)


# ------------------------------------------------------------------------ ch4-backends
BACKEND_KEYS = (  # (metrics key, column, format)
    ("covered_area_m2", "covered area (m²)", ".0f"),
    ("efficiency_eta", "eta", ".3f"),
    ("mission_time_s", "mission time (s)", ".1f"),
    ("min_distance_m", "min distance (m)", ".3f"),
    ("solve_ms_median", "solve median (ms)", ".3f"),
)


def backend_runs(*, quick: bool = False) -> list[Run]:
    """Every shipped ch. 4 scenario (seed 0) with the rti and the exact backend."""
    sizes = (3,) if quick else SIZES
    return [
        Run(f"{path}_n{n}_{backend}", f"ch4_{path}_n{n}", (f'nmpc.backend="{backend}"',))
        for path in PATHS
        for n in sizes
        for backend in ("rti", "exact")
    ]


def backend_summary(results: dict[str, dict], out_dir: Path) -> dict:
    labels = sorted({k.rsplit("_", 1)[0] for k in results})
    rows = {
        label: {
            b: {k: results[f"{label}_{b}"][k] for k, _, _ in BACKEND_KEYS} for b in ("rti", "exact")
        }
        for label in labels
    }
    gap = max(
        abs(r["rti"]["covered_area_m2"] / r["exact"]["covered_area_m2"] - 1) for r in rows.values()
    )
    eta_gap = max(
        abs(r["rti"]["efficiency_eta"] - r["exact"]["efficiency_eta"]) for r in rows.values()
    )
    time_gap = max(
        abs(r["rti"]["mission_time_s"] / r["exact"]["mission_time_s"] - 1) for r in rows.values()
    )
    speedup = [r["exact"]["solve_ms_median"] / r["rti"]["solve_ms_median"] for r in rows.values()]
    return {
        "scenarios": rows,
        "largest_area_difference": gap,
        "largest_eta_difference": eta_gap,
        "largest_mission_time_difference": time_gap,
        "solve_speedup": [min(speedup), max(speedup)],
    }


def render_backends(s: dict) -> dict[str, str]:
    lines = [
        "| scenario | " + " | ".join(name for _, name, _ in BACKEND_KEYS) + " |",
        "| --- |" + " --- |" * len(BACKEND_KEYS),
    ]
    for label, r in s["scenarios"].items():
        cells = [f"{r['rti'][k]:{f}} / {r['exact'][k]:{f}}" for k, _, f in BACKEND_KEYS]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lo, hi = s["solve_speedup"]
    lines += ["", f"Largest differences, rti against exact: covered area "
                  f"{100 * s['largest_area_difference']:.1f} %, eta "
                  f"{s['largest_eta_difference']:.3f}, mission time "
                  f"{100 * s['largest_mission_time_difference']:.1f} %; rti solves "
                  f"{lo:.0f}-{hi:.0f}x faster."]  # fmt: skip
    return {"table": "Each cell: rti / exact (seed 0).\n\n" + "\n".join(lines)}


BACKENDS = Reproduction(
    title="Ch. 4: RTI (one SQP iteration per sample) vs exact (IPOPT to convergence)",
    runs=backend_runs,
    summarise=backend_summary,
    render=render_backends,
)
