"""Ch. 4 performance targets (issue 2), measured by `mascot bench`.

- median NMPC solve per agent (rti backend) <= 0.5 ms, beside Ts and beside the exact backend
  measured on the same mission;
- a whole N = 6 sine mission at least 5x faster than real time, on one core.
"""

from __future__ import annotations

import time

import numpy as np

from mascot.benchmarks import BenchRow, one_core
from mascot.run.pipeline import simulate
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR


def _solve_ms(backend: str, max_time_s: float) -> tuple[float, float]:
    sc = load_scenario(
        EXPERIMENTS_DIR / "ch4_sine_n5.toml",
        [f'nmpc.backend="{backend}"', f"simulation.max_time_s={max_time_s}"],
    )
    out = simulate(sc)
    return float(np.median(out.result.solve_ms)), sc.simulation.ts_s * 1e3


def benchmarks(quick: bool = False) -> list[BenchRow]:
    rti_ms, ts_ms = _solve_ms("rti", 30.0 if quick else 120.0)
    exact_ms, _ = _solve_ms("exact", 10.0 if quick else 30.0)
    rows = [
        BenchRow(
            "NMPC solve per agent, rti (N=5 sine)",
            f"{rti_ms:.3f} ms",
            f"Ts = {ts_ms:.0f} ms",
            rti_ms / ts_ms,
            "<= 0.5 ms",
            rti_ms <= 0.5,
        ),
        BenchRow(
            "NMPC solve per agent, rti vs exact",
            f"{rti_ms:.3f} ms",
            f"exact {exact_ms:.3f} ms",
            rti_ms / exact_ms,
            "< 1 (rti faster)",
            rti_ms < exact_ms,
        ),
    ]
    sc = load_scenario(
        EXPERIMENTS_DIR / "ch4_sine_n6.toml", ["simulation.max_time_s=60"] if quick else []
    )
    with one_core():
        t0 = time.perf_counter()
        out = simulate(sc)
        wall = time.perf_counter() - t0
    mission = float(out.result.time[-1])
    rows.append(
        BenchRow(
            "N=6 sine mission, real-time factor",
            f"wall {wall:.1f} s",
            f"mission {mission:.0f} s",
            mission / wall,
            ">= 5x real time",
            mission / wall >= 5.0,
        )
    )
    return rows
