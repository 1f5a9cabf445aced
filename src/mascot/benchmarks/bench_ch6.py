"""Chapter-6 targets (issue "Event-triggered distributed MPC"), measured by `mascot bench`.

- NMPC solve per agent with 7 neighbours (N = 8, experiment A's bandwidth-aware problem):
  median <= 1.0 ms on the default backend, p95 reported, every available backend side by side
  on the same closed loop (thesis: 2.1 ms with acados at N = 8); the default's median at most
  half acados' (SQP-RTI + HPIPM) in the same run, where the extra is installed (else its
  ratio to the piqp path is reported, not judged);
- trigger evaluation (6.15)-(6.16) < 0.05 ms;
- N = 32 with neighbour pruning faster than real time;
- the experiment-A sweep (1,200 runs) in under 15 minutes with --jobs 2: one run of each of
  its 24 points, run by the study engine on two processes, gives runs per minute, the
  projected time of the sweep, and that on M cores.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from mascot.benchmarks import BenchRow, one_core
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR

SOLVE_TARGET_MS = 1.0
TRIGGER_TARGET_MS = 0.05
SWEEP_TARGET_MIN = 15.0
ACADOS_RATIO_TARGET = 0.5
DEFAULT = "rti (CasADi + DAQP, default)"
ACADOS = "acados (SQP-RTI + HPIPM)"
PIQP = "rti (CasADi + piqp)"
SWEEP_RUNS = 1200
# A quarter of the figure-eight with experiment A's cost: long enough for stable percentiles,
# short enough for the converged backend.
SOLVE_LOOP = ('path.kind="figure_eight"', "swarm.n_agents=8")


def _mission(sets: list[str]):
    from mascot.systems.et_dmpc.build import build_mission

    sc = load_scenario(EXPERIMENTS_DIR / "ch6_expA_n5.toml", sets)
    return build_mission(sc).run()


def _backends() -> list[tuple[str, list[str]]]:
    cases = [
        (DEFAULT, ['nmpc.backend="rti"']),
        (PIQP, ['nmpc.backend="rti"', 'nmpc.qp_solver="piqp"']),
        ("exact (IPOPT)", ['nmpc.backend="exact"']),
    ]
    try:
        from mascot.controllers.acados_backend import require_acados

        require_acados()
        cases.append((ACADOS, ['nmpc.backend="acados"']))
    except ImportError:
        pass
    return cases


def _sweep_rate(jobs: int, quick: bool) -> tuple[float, int]:
    """Runs per minute of the experiment-A sweep's points, one seed each, on `jobs` processes."""
    from mascot.run.engine import run_plan
    from mascot.run.executors import open_executor
    from mascot.run.sweep import load_sweep

    sweep = load_sweep(EXPERIMENTS_DIR / "ch6_expA_sweep.toml")
    k = sweep.spec.seeds  # the plan is point-major: the first run of each point
    plan = sweep.plan[:: k * (4 if quick else 1)]
    with tempfile.TemporaryDirectory() as tmp, open_executor("local", jobs=jobs) as ex:
        start = time.perf_counter()
        run_plan(plan, Path(tmp) / "s", kind="sweep", executor=ex, sweep="bench")
        wall = time.perf_counter() - start
    return 60.0 * len(plan) / wall, len(plan)


def benchmarks(quick: bool = False) -> list[BenchRow]:
    rows = []
    loop = [*SOLVE_LOOP, f"path.laps={0.1 if quick else 0.25}"]
    with one_core():
        results = {name: _mission([*loop, *sets]) for name, sets in _backends()}
    default = results[DEFAULT]
    base_ms = float(np.median(default.solve_ms))
    for name, r in results.items():
        med, p95 = float(np.median(r.solve_ms)), float(np.percentile(r.solve_ms, 95))
        rows.append(
            BenchRow(
                f"ch6 NMPC solve per agent, 7 neighbours, {name}",
                f"median {med:.3f} ms, p95 {p95:.3f} ms",
                f"default {base_ms:.3f} ms",
                med / base_ms,
                f"default median <= {SOLVE_TARGET_MS:g} ms",
                med <= SOLVE_TARGET_MS if r is default else True,
            )
        )
    reference = ACADOS if ACADOS in results else PIQP
    ref_ms = float(np.median(results[reference].solve_ms))
    rows.append(
        BenchRow(
            f"ch6 NMPC solve per agent, 7 neighbours, default against {reference}",
            f"median {base_ms:.3f} ms",
            f"{reference} {ref_ms:.3f} ms",
            base_ms / ref_ms,
            f"<= {ACADOS_RATIO_TARGET:g}x acados"
            + ("" if reference == ACADOS else " (not installed: not judged)"),
            base_ms <= ACADOS_RATIO_TARGET * ref_ms if reference == ACADOS else True,
        )
    )
    trig = float(np.median(default.trigger_ms))
    rows.append(
        BenchRow(
            "ch6 trigger evaluation per agent and step",
            f"median {trig:.4f} ms (max {float(default.trigger_ms.max()):.3f})",
            f"solve {base_ms:.3f} ms",
            trig / base_ms,
            f"< {TRIGGER_TARGET_MS:g} ms",
            trig < TRIGGER_TARGET_MS,
        )
    )
    n = 16 if quick else 32
    with one_core():
        big = _mission([f"swarm.n_agents={n}", "comm.radius_m=6.0"])
    sim = float(big.time[-1])
    rows.append(
        BenchRow(
            f"ch6 experiment A, N={n} pruned, real-time factor",
            f"wall {big.wall_time_s:.1f} s (solve median {np.median(big.solve_ms):.3f} ms)",
            f"mission {sim:.0f} s",
            sim / big.wall_time_s,
            "> 1x real time",
            sim > big.wall_time_s,
        )
    )
    rate, runs = _sweep_rate(2, quick)
    projected = SWEEP_RUNS / rate
    rows.append(
        BenchRow(
            f"ch6 experiment-A sweep, --jobs 2 ({runs} runs over its points)",
            f"{rate:.1f} runs/min: 1,200 runs in {projected:.0f} min "
            f"(on M cores ~ {projected * 2:.0f}/M min)",
            f"{SWEEP_TARGET_MIN:.0f} min",
            projected / SWEEP_TARGET_MIN,
            f"<= {SWEEP_TARGET_MIN:.0f} min",
            projected <= SWEEP_TARGET_MIN,
        )
    )
    return rows
