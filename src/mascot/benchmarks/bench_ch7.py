"""Ch. 7 performance targets (issues 4 and 16), measured by `mascot bench`.

One 200 s mission of the 9-agent grid with 100 Hz control:

- the agent mission (nine `GridAgent`s on the lockstep executor, their messages through the
  transport) against the same law flown by one vectorised loop (`benchmarks.grid_loop`, which
  reproduces the agent mission bit for bit), in the same run: <= 1.3x its wall time;
- the whole run as `mascot run` makes it, coverage bookkeeping included (the gap test on every
  step, covered area and CP(t) every 0.1 s: everything `metrics.json` holds), at least 60x
  faster than real time on one core.
"""

from __future__ import annotations

import time

from mascot.benchmarks import BenchRow, one_core
from mascot.benchmarks.grid_loop import vectorised_grid_mission
from mascot.run.pipeline import simulate
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.systems.grid.build import build_grid_mission

TARGET_SPEEDUP = 60.0
TARGET_RATIO = 1.3


def benchmarks(quick: bool = False) -> list[BenchRow]:
    horizon = 50.0 if quick else 200.0
    sc = load_scenario(EXPERIMENTS_DIR / "ch7_grid_n9.toml", [f"simulation.max_time_s={horizon}"])
    build_grid_mission(sc).run()  # the compiled kernels loaded before any timing
    with one_core():
        t0 = time.perf_counter()
        build_grid_mission(sc).run()
        agents = time.perf_counter() - t0
        t0 = time.perf_counter()
        vectorised_grid_mission(sc)
        loop = time.perf_counter() - t0
        t0 = time.perf_counter()
        out = simulate(sc)
        wall = time.perf_counter() - t0
    simulated = out.metrics["mission_time_s"]
    speedup = simulated / wall
    ratio = agents / loop
    return [
        BenchRow(f"ch7 grid agent mission {simulated:.0f} s (N=9, 100 Hz) vs one vectorised loop",
                 f"wall {agents:.2f} s", f"vectorised loop {loop:.2f} s", ratio,
                 f"<= {TARGET_RATIO:g}x", ratio <= TARGET_RATIO),
        BenchRow(f"ch7 grid mission {simulated:.0f} s (N=9, 100 Hz, metrics included)",
                 f"wall {wall:.2f} s", f"simulated {simulated:.0f} s", speedup,
                 f">= {TARGET_SPEEDUP:.0f}x real time", speedup >= TARGET_SPEEDUP),
    ]  # fmt: skip
