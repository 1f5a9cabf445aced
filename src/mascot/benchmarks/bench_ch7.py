"""Ch. 7 performance target (issue 4), measured by `mascot bench`.

One 200 s mission of the 9-agent grid with 100 Hz control, coverage bookkeeping included (the
gap test on every step, covered area and CP(t) every 0.1 s: everything `metrics.json` holds),
at least 20x faster than real time on one core. The baseline is the simulated time itself.
"""

from __future__ import annotations

import time

from mascot.benchmarks import BenchRow, one_core
from mascot.run.pipeline import simulate
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR

TARGET_SPEEDUP = 20.0


def benchmarks(quick: bool = False) -> list[BenchRow]:
    horizon = 50.0 if quick else 200.0
    sc = load_scenario(EXPERIMENTS_DIR / "ch7_grid_n9.toml", [f"simulation.max_time_s={horizon}"])
    with one_core():
        t0 = time.perf_counter()
        out = simulate(sc)
        wall = time.perf_counter() - t0
    simulated = out.metrics["mission_time_s"]
    speedup = simulated / wall
    return [
        BenchRow(f"ch7 grid mission {simulated:.0f} s (N=9, 100 Hz, metrics included)",
                 f"wall {wall:.2f} s", f"simulated {simulated:.0f} s", speedup,
                 f">= {TARGET_SPEEDUP:.0f}x real time", speedup >= TARGET_SPEEDUP),
    ]  # fmt: skip
