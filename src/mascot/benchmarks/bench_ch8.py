"""Ch. 8 performance targets (issue 3), measured by `mascot bench`.

- the 1 s day (Example 1, N = 5) in under 1 s of wall time;
- the 1 ms day at converter level (86.4 M samples per battery) in under 120 s on one core.

Both exclude numba's one-off compilation (cached on disk after the first run): each loop is
run once on a short horizon first.
"""

from __future__ import annotations

import time

from mascot.benchmarks import BenchRow, one_core
from mascot.run.pipeline import simulate
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR


def _timed(name: str, overrides: list[str]) -> tuple[float, float]:
    sc = load_scenario(EXPERIMENTS_DIR / f"{name}.toml", overrides)
    with one_core():
        t0 = time.perf_counter()
        simulate(sc)
        return time.perf_counter() - t0, sc.simulation.duration_s


def benchmarks(quick: bool = False) -> list[BenchRow]:
    _timed("ch8_example1_day", ["simulation.duration_s=60"])  # compile / load the cache
    _timed("ch8_fullday_converter", ["simulation.duration_s=1"])
    wall, day = _timed("ch8_example1_day", [])
    rows = [
        BenchRow("ch8 day at 1 s (N=5, ideal converters)", f"wall {wall:.3f} s",
                 "budget 1 s", wall / 1.0, "< 1 (under 1 s)", wall < 1.0),
    ]  # fmt: skip
    horizon = ["simulation.duration_s=3600"] if quick else []
    wall, span = _timed("ch8_fullday_converter", horizon)
    budget = 120.0 * span / 86400.0
    rows.append(
        BenchRow(f"ch8 {span / 3600:.0f} h at 1 ms (N=5, converter + PI)", f"wall {wall:.1f} s",
                 f"budget {budget:.1f} s", wall / budget, "< 1 (120 s per day)", wall < budget)
    )  # fmt: skip
    return rows
