"""Chapter-5 targets (issue "Online coverage path planning"), measured by `mascot bench`.

- the leader's planner and its coverage bookkeeping per step (observe the footprints + plan
  the next step, `planners.online_coverage`): <= 0.5 ms, and flat with the mission's length
  (the median over its last 500 steps against its first 500). Measured by replaying a flown
  N = 3 rectangle mission (about 5,300 steps) through a fresh planner, so it times exactly the
  calls the leader makes; the ratio against the NMPC solve of the same mission is reported;
- a whole N = 10 rectangle mission on one core: wall time / simulated time < 1.
"""

from __future__ import annotations

import time

import numpy as np

from mascot.benchmarks import BenchRow, one_core
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR

PLANNER_TARGET_MS = 0.5
FLAT_TARGET = 1.5  # last 500 steps / first 500 steps
WINDOW = 500


def _build(name: str, sets: list[str]):
    from mascot.systems.online_planner.build import build_coverage_mission

    return build_coverage_mission(load_scenario(EXPERIMENTS_DIR / f"{name}.toml", sets))


def _replay(mission, result) -> np.ndarray:
    """ms per step of the leader's planner over the flown footprints of `result`."""
    reference = mission.agents[0].reference
    reference.reset()
    planner, tan_half = reference.planner, reference.tan_half
    times = np.empty(len(result.time))
    for k, swarm in enumerate(result.positions):
        centres, half = swarm[:, :2], swarm[:, 2] * tan_half
        t0 = time.perf_counter()
        planner.observe(k, centres, half)
        planner.plan(k, centres, half)
        times[k] = (time.perf_counter() - t0) * 1e3
    return times


def benchmarks(quick: bool = False) -> list[BenchRow]:
    sets = ["simulation.max_time_s=150"] if quick else []
    with one_core():
        mission = _build("ch5_rect_n3", sets)
        result = mission.run()
        per_step = _replay(mission, result)
    first, last = np.median(per_step[:WINDOW]), np.median(per_step[-WINDOW:])
    solve = float(np.median(result.solve_ms))
    rows = [
        BenchRow(
            f"ch5 planner + coverage bookkeeping per step ({len(per_step)} steps, N=3)",
            f"median {np.median(per_step):.3f} ms (first {WINDOW} {first:.3f}, last {last:.3f})",
            f"NMPC solve median {solve:.3f} ms",
            float(np.median(per_step)) / solve,
            f"<= {PLANNER_TARGET_MS:g} ms",
            float(np.median(per_step)) <= PLANNER_TARGET_MS,
        ),
        BenchRow(
            "ch5 planner per step, last 500 / first 500 steps",
            f"last {last:.3f} ms",
            f"first {first:.3f} ms",
            float(last / first),
            f"<= {FLAT_TARGET:g} (flat)",
            float(last / first) <= FLAT_TARGET,
        ),
    ]
    with one_core():
        big = _build("ch5_rect_n10", ["simulation.max_time_s=60"] if quick else [])
        t0 = time.perf_counter()
        r10 = big.run()
        wall = time.perf_counter() - t0
    sim = float(r10.time[-1])
    rows.append(
        BenchRow(
            "ch5 N=10 rectangle mission on one core, wall / simulated time",
            f"wall {wall:.1f} s",
            f"mission {sim:.0f} s",
            wall / sim,
            "< 1",
            wall / sim < 1.0,
        )
    )
    return rows
