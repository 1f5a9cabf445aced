"""`mascot reproduce <chapter>`: run a chapter's study and write report.md beside the thesis.

A reproduction is a plan (a list of runs, each a scenario file plus overrides and a seed) and a
report built from the runs' metrics. Runs are independent, so they go to a process pool; each
writes its own metrics file, and a run whose metrics already exist for the same resolved scenario is
not run again (an interrupted reproduction resumes where it stopped).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mascot.scenarios.registry import EXPERIMENTS_DIR

__all__ = ["REPRODUCTIONS", "Reproduction", "Run"]


@dataclass(frozen=True)
class Run:
    """One mission of a study: a shipped scenario, overrides, and whether to keep its plots."""

    label: str
    scenario: str  # file stem in experiments/
    overrides: tuple[str, ...] = ()
    keep_folder: bool = False  # write the full run folder (trace + plots), not only metrics

    def execute(self, out_dir: Path) -> dict:
        """Run (or reuse) this mission; return its metrics."""
        from mascot.apps.pipeline import run_scenario, simulate
        from mascot.scenarios.loading import load_scenario, scenario_to_toml

        sc = load_scenario(EXPERIMENTS_DIR / f"{self.scenario}.toml", list(self.overrides))
        # Reuse a stored run only if it was made from the same resolved scenario: an edited
        # scenario file (or a changed default) must not leave stale numbers in the report.
        digest = hashlib.sha256(scenario_to_toml(sc).encode()).hexdigest()
        metrics_file = out_dir / "runs" / f"{self.label}.json"
        if metrics_file.is_file():
            stored = json.loads(metrics_file.read_text())
            if stored.pop("scenario_sha256", None) == digest:
                return stored
        if self.keep_folder:
            metrics = run_scenario(sc, out_dir / self.label).metrics
        else:
            metrics = simulate(sc).metrics
        metrics_file.parent.mkdir(parents=True, exist_ok=True)
        stored = {**metrics, "scenario_sha256": digest}
        metrics_file.write_text(json.dumps(stored, indent=2) + "\n")
        return metrics


def _execute(args: tuple[Run, Path]) -> dict:
    run, out_dir = args
    return run.execute(out_dir)


@dataclass(frozen=True)
class Reproduction:
    runs: Callable[..., list[Run]]
    report: Callable[[dict[str, dict], Path], Path]
    description: str = ""

    def execute(
        self, runs: list[Run], out_dir: Path, *, jobs: int = 2, progress: Callable | None = None
    ) -> Path:
        out_dir.mkdir(parents=True, exist_ok=True)
        results: dict[str, dict] = {}
        tasks = [(r, out_dir) for r in runs]
        if jobs == 1:
            iterator = map(_execute, tasks)
            pool = None
        else:
            pool = ProcessPoolExecutor(max_workers=jobs)
            iterator = pool.map(_execute, tasks)
        try:
            for k, (run, metrics) in enumerate(zip(runs, iterator, strict=True)):
                results[run.label] = metrics
                if progress is not None:
                    progress(k + 1, len(runs))
        finally:
            if pool is not None:
                pool.shutdown(cancel_futures=True)
        return self.report(results, out_dir)


# ---------------------------------------------------------------------------------- ch. 4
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


def ch4_runs(*, quick: bool = False) -> list[Run]:
    """Tables 4.2/4.3 (3 paths x N in {3, 5, 6}) and the leader-speed study, over seeds.

    The thesis ran one bandwidth draw per case; the trends here are averaged over seeds
    0..4 (one with --quick) so they do not hinge on a single random field.
    """
    seeds = range(1 if quick else 5)
    runs = [
        Run(f"{path}_n{n}_seed{s}", f"ch4_{path}_n{n}", (f"seed={s}",), keep_folder=s == 0)
        for path in PATHS
        for n in SIZES
        for s in seeds
    ]
    runs += [
        Run(f"speed{v:.2f}_seed{s}", "ch4_sine_n5", (f"seed={s}", f"nmpc.leader_uxy_max_mps={v}"))
        for v in SPEEDS
        if v != 0.7
        for s in seeds
    ]
    return runs


def _stat(values: list[float], digits: int = 2) -> str:
    a = np.asarray(values, dtype=float)
    mean = f"{a.mean():.{digits}f}"
    return mean if len(a) == 1 else f"{mean} ± {a.std(ddof=1):.{digits}f}"


def _row(label: str, ours: list[list[float]], thesis: tuple[float, ...], *extra: str) -> str:
    """One markdown row of "ours | thesis" cells (the bar escaped inside a cell)."""
    cells = [f"{_stat(o)} \\| {t:.2f}" for o, t in zip(ours, thesis, strict=True)]
    return "| " + " | ".join([label, *cells, *extra]) + " |"


def ch4_report(results: dict[str, dict], out_dir: Path) -> Path:
    """Write report.md (Tables 4.2, 4.3, speed study, invariants) and its plots."""
    from mascot.plots.coverage import plot_ch4_summary

    seeds = sorted({int(k.rsplit("seed", 1)[1]) for k in results})

    def metric(label: str, key: str) -> list[float]:
        return [results[f"{label}_seed{s}"][key] for s in seeds if f"{label}_seed{s}" in results]

    area = {p: [metric(f"{p}_n{n}", "covered_area_m2") for n in SIZES] for p in PATHS}
    norm = {p: [list(np.array(a) / np.array(area[p][0])) for a in area[p]] for p in PATHS}
    eta = {p: [metric(f"{p}_n{n}", "efficiency_eta") for n in SIZES] for p in PATHS}
    speed_eta = [
        metric("sine_n5" if v == 0.7 else f"speed{v:.2f}", "efficiency_eta") for v in SPEEDS
    ]
    lines = [
        "# Thesis ch. 4 reproduced",
        "",
        f"Command: `mascot reproduce ch4{' --quick' if len(seeds) == 1 else ''}`; "
        f"seeds {seeds[0]}..{seeds[-1]} (mean ± sample std over seeds where there are several).",
        "Our areas, aperture and bandwidth draws differ from the thesis' (which it does not give),",
        "so the absolute numbers differ; the trends are the claims.",
        "",
        "## Table 4.2: total scanned area normalised by N = 3 (ours | thesis)",
        "",
        "| path | N = 3 | N = 5 | N = 6 | area N = 3 (m²) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for p in PATHS:
        lines.append(_row(p, norm[p], THESIS_TABLE_4_2[p], f"{np.mean(area[p][0]):.0f}"))
    lines += [
        "",
        "## Table 4.3: efficiency eta = 1 - T_S / T_tot, Eq. (4.20) (ours | thesis)",
        "",
        "| path | N = 3 | N = 5 | N = 6 |",
        "| --- | --- | --- | --- |",
    ]
    for p in PATHS:
        lines.append(_row(p, eta[p], THESIS_TABLE_4_3[p]))
    lines += [
        "",
        "## Leader speed limit vs efficiency, N = 5, sine path (Sec. 4.6)",
        "",
        "| leader u_xy,max (m/s) | eta ours | eta thesis |",
        "| --- | --- | --- |",
    ]
    for v, e, t in zip(SPEEDS, speed_eta, THESIS_SPEED_ETA, strict=True):
        lines.append(f"| {v:.2f} | {_stat(e)} | {t:.2f} |")
    all_runs = list(results.values())
    lines += [
        "",
        "## Invariants over all runs",
        "",
        f"- minimum inter-agent distance: {min(m['min_distance_m'] for m in all_runs):.3f} m "
        f"(2 R_safe = {all_runs[0]['safety_distance_m']:.1f} m)",
        f"- solver failures: {sum(m['solver_failures'] for m in all_runs)} of "
        f"{sum(m['solver_calls'] for m in all_runs)} solves",
        f"- missions completed: {sum(m['mission_complete'] for m in all_runs)} of {len(all_runs)}",
        "- altitude RMSE after the transient (worst agent of any run): "
        f"{max(max(m['altitude_rmse_after_transient_m']['per_agent']) for m in all_runs):.3f} m",
        "",
        "![summary](ch4_summary.png)",
        "",
        "Run folders with plots (seed 0): "
        + ", ".join(f"`{p}_n{n}_seed0/`" for p in PATHS for n in SIZES),
        "",
    ]
    fig = plot_ch4_summary(
        sizes=SIZES,
        norm_area={p: [float(np.mean(v)) for v in norm[p]] for p in PATHS},
        thesis_area=THESIS_TABLE_4_2,
        speeds=SPEEDS,
        speed_eta=[(float(np.mean(e)), float(np.std(e))) for e in speed_eta],
        thesis_speed_eta=THESIS_SPEED_ETA,
    )
    fig.savefig(out_dir / "ch4_summary.png", dpi=130)
    summary = {
        "table_4_2_normalised_area": {p: [float(np.mean(v)) for v in norm[p]] for p in PATHS},
        "table_4_3_efficiency_eta": {p: [float(np.mean(v)) for v in eta[p]] for p in PATHS},
        "speed_study_efficiency_eta": {
            f"{v:.2f}": float(np.mean(e)) for v, e in zip(SPEEDS, speed_eta, strict=True)
        },
        "seeds": seeds,
    }
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    report = out_dir / "report.md"
    report.write_text("\n".join(lines))
    return report


def ch4_backend_runs(*, quick: bool = False) -> list[Run]:
    """Every shipped ch. 4 scenario (seed 0) with the rti and the exact backend."""
    sizes = (3,) if quick else SIZES
    return [
        Run(f"{path}_n{n}_{backend}_seed0", f"ch4_{path}_n{n}", (f'nmpc.backend="{backend}"',))
        for path in PATHS
        for n in sizes
        for backend in ("rti", "exact")
    ]


def ch4_backend_report(results: dict[str, dict], out_dir: Path) -> Path:
    """How close the RTI closed loop stays to the converged (exact) one, per scenario."""
    keys = (
        "covered_area_m2",
        "efficiency_eta",
        "mission_time_s",
        "min_distance_m",
        "solve_ms_median",
    )
    lines = [
        "# Ch. 4: RTI (one SQP iteration per sample) vs exact (IPOPT to convergence)",
        "",
        "Command: `mascot reproduce ch4-backends`. Each cell: rti / exact.",
        "",
        "| scenario | covered area (m²) | eta | mission time (s) | min distance (m) "
        "| solve median (ms) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    labels = sorted({k.removesuffix("_rti_seed0").removesuffix("_exact_seed0") for k in results})
    for label in labels:
        rti, exact = results[f"{label}_rti_seed0"], results[f"{label}_exact_seed0"]
        cells = [f"{rti[k]:.4g} / {exact[k]:.4g}" for k in keys]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    area_gap = [
        abs(
            results[f"{lb}_rti_seed0"]["covered_area_m2"]
            / results[f"{lb}_exact_seed0"]["covered_area_m2"]
            - 1
        )
        for lb in labels
    ]
    lines += ["", f"Largest relative covered-area difference: {100 * max(area_gap):.1f} %.", ""]
    report = out_dir / "report.md"
    report.write_text("\n".join(lines))
    return report


# ---------------------------------------------------------------------------------- ch. 8
def ch8_runs(*, quick: bool = False) -> list[Run]:
    """Examples 1-3, and Example 1 again with the voltage-regulation loop."""
    return [
        Run("example1", "ch8_example1_day", keep_folder=True),
        Run("example1_voltage_regulation", "ch8_example1_day",
            ("voltage_regulation.enabled=true",), keep_folder=True),
        Run("example2", "ch8_example2_mode4", keep_folder=True),
        Run("example3", "ch8_example3_converter", keep_folder=True),
    ]  # fmt: skip


def ch8_report(results: dict[str, dict], out_dir: Path) -> Path:
    """report.md: the examples' claims as measured, the current-loop design, V_bus with and
    without the voltage loop."""
    from dataclasses import replace

    from mascot.controllers.pi import THESIS_PI_GAINS, loop_analysis
    from mascot.models.converter import FAST_FILTER, THESIS_SLOW_FILTER
    from mascot.plots.microgrid import plot_bus_voltage
    from mascot.simulation.microgrid_results import MicrogridResult

    keys = (
        ("consensus_time_s", "consensus time (s)"),
        ("soc_spread_final", "final SoC spread"),
        ("circulating_current_events", "circulating-current samples"),
        ("unserved_energy_wh", "unserved energy (Wh)"),
        ("curtailed_energy_wh", "curtailed energy (Wh)"),
        ("bus_voltage_max_dev_v", "max V_bus deviation (V)"),
        ("charge_balance_error_ah", "charge balance error (Ah)"),
    )
    runs = list(results)
    lines = [
        "# Thesis ch. 8 reproduced",
        "",
        "Command: `mascot reproduce ch8`. Example 1 runs on a real day (pvlib TMY3 sun and",
        "wind, a demandlib VDI 4655 household), so its numbers differ from the thesis'",
        "synthetic day; the claims are the properties below.",
        "",
        "| metric | " + " | ".join(runs) + " |",
        "| --- |" + " --- |" * len(runs),
    ]
    for key, label in keys:
        cells = []
        for r in runs:
            v = results[r][key]
            cells.append("never" if v is None else f"{v:.4g}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    for mode in range(1, 5):
        cells = [f"{results[r]['time_in_mode_s'][f'mode_{mode}']:.4g}" for r in runs]
        lines.append(f"| time in mode {mode} (s) | " + " | ".join(cells) + " |")
    fast = loop_analysis(FAST_FILTER, THESIS_PI_GAINS)
    slow = loop_analysis(THESIS_SLOW_FILTER, THESIS_PI_GAINS)
    slow_low = loop_analysis(replace(THESIS_SLOW_FILTER, gain_a=4.0), THESIS_PI_GAINS)
    lines += [
        "",
        "## Current loop (k_P = 0.001, k_I = 40, Ts = 1 ms)",
        "",
        "| converter | resonance (Hz) | stable | settling (samples, 2 %) | gain margin | "
        "phase margin (deg) | max stable K (A/unit) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for label, rep in (
        ("fast: 10 uH / 10 uF, K = 25", fast),
        ("thesis: 1 mH / 1 mF, K = 25", slow),
        ("thesis: 1 mH / 1 mF, K = 4", slow_low),
    ):
        settle = "-" if rep.settling_samples is None else str(rep.settling_samples)
        lines.append(
            f"| {label} | {rep.resonance_hz:.0f} | {rep.stable} | {settle} | "
            f"{rep.gain_margin:.2f} | {rep.phase_margin_deg:.1f} | {rep.max_stable_gain_a:.1f} |"
        )
    lines += [
        "",
        "![current loop](example3/current_loop.png)",
        "",
        "## Bus voltage with and without the voltage-regulation loop (Example 1)",
        "",
        f"Max deviation without: {results['example1']['bus_voltage_max_dev_v']:.3f} V; with "
        f"(tau = 5 s): {results['example1_voltage_regulation']['bus_voltage_max_dev_v']:.3f} V.",
        "",
        "![bus voltage](bus_voltage_comparison.png)",
        "",
        "Run folders with all plots: " + ", ".join(f"`{r}/`" for r in runs),
        "",
    ]
    without = MicrogridResult.read(out_dir / "example1" / "trace.npz")
    with_loop = MicrogridResult.read(out_dir / "example1_voltage_regulation" / "trace.npz")
    fig = plot_bus_voltage(without, other=with_loop)
    fig.savefig(out_dir / "bus_voltage_comparison.png", dpi=130)
    report = out_dir / "report.md"
    report.write_text("\n".join(lines))
    return report


REPRODUCTIONS: dict[str, Reproduction] = {
    "ch8": Reproduction(runs=ch8_runs, report=ch8_report, description="Examples 1-3, V_bus loop"),
    "ch4": Reproduction(
        runs=ch4_runs, report=ch4_report, description="Tables 4.2, 4.3, speed study"
    ),
    "ch4-backends": Reproduction(
        runs=ch4_backend_runs, report=ch4_backend_report, description="rti vs exact closed loops"
    ),
}

# The ch. 7 study lives in its own module (it needs Run from this one).
from mascot.apps.reproduce_ch7 import ch7_report, ch7_runs  # noqa: E402

REPRODUCTIONS["ch7"] = Reproduction(
    runs=ch7_runs, report=ch7_report, description="grid formation, rendezvous, vs ch. 4"
)
