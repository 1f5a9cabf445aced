"""Ch. 4 performance targets (issues 2 and 16), measured by `mascot bench`.

- median NMPC solve per agent (rti backend) <= 0.5 ms, beside Ts, beside the exact backend
  measured on the same mission, and no slower than the hand-condensed problem mascot solved
  before the stage form (`benchmarks.condensed_ch4`), timed on the very same sequence of
  problems (each agent's measured state and stage parameters, recorded from one mission);
- a whole N = 6 sine mission at least 50x faster than real time, on one core.
"""

from __future__ import annotations

import time

import numpy as np

from mascot.benchmarks import BenchRow, one_core
from mascot.benchmarks.condensed_ch4 import CondensedNmpc
from mascot.run.pipeline import simulate
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.systems.path_nmpc.build import build_swarm_mission

TARGET_SPEEDUP = 50.0


def _solve_ms(backend: str, max_time_s: float) -> tuple[float, float]:
    sc = load_scenario(
        EXPERIMENTS_DIR / "ch4_sine_n5.toml",
        [f'nmpc.backend="{backend}"', f"simulation.max_time_s={max_time_s}"],
    )
    out = simulate(sc)
    return float(np.median(out.result.solve_ms)), sc.simulation.ts_s * 1e3


def _recorded(max_time_s: float):
    """Every agent's (controller, [(x0, stage parameters)]) over one N = 5 mission."""
    sc = load_scenario(
        EXPERIMENTS_DIR / "ch4_sine_n5.toml", [f"simulation.max_time_s={max_time_s}"]
    )
    mission = build_swarm_mission(sc)
    calls = []
    for agent in mission.agents:
        mpc, seen = agent.controller.mpc, []
        solve = mpc.solve

        def recording(x0, params, solve=solve, seen=seen):
            seen.append((x0.copy(), params.copy()))
            return solve(x0, params)

        mpc.solve = recording
        calls.append((agent.controller, seen))
    mission.run()
    return calls


def _stage_vs_condensed(max_time_s: float) -> tuple[float, float]:
    """Median ms per solve of the stage form and of the condensed baseline on the same
    recorded problems, on one core, the two solves of each problem back to back (so a load
    on the machine weighs on both alike)."""
    stage, condensed = [], []
    for ctrl, problems in _recorded(max_time_s):
        del ctrl.mpc.solve  # the recorder off: the class's method again
        ctrl.reset()
        baseline = CondensedNmpc(ctrl.ocp_settings)
        with one_core():
            for x0, params in problems:
                t0 = time.perf_counter()
                ctrl.mpc.solve(x0, params)
                t1 = time.perf_counter()
                baseline.solve(x0, params)
                t2 = time.perf_counter()
                stage.append(t1 - t0)
                condensed.append(t2 - t1)
    return 1e3 * float(np.median(stage)), 1e3 * float(np.median(condensed))


def benchmarks(quick: bool = False) -> list[BenchRow]:
    rti_ms, ts_ms = _solve_ms("rti", 30.0 if quick else 120.0)
    exact_ms, _ = _solve_ms("exact", 10.0 if quick else 30.0)
    stage_ms, condensed_ms = _stage_vs_condensed(30.0 if quick else 120.0)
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
        BenchRow(
            "NMPC solve per agent, stage form vs the hand-condensed problem (same problems)",
            f"median {stage_ms:.3f} ms",
            f"condensed {condensed_ms:.3f} ms",
            stage_ms / condensed_ms,
            "<= 1 (no slower)",
            stage_ms <= condensed_ms,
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
            f">= {TARGET_SPEEDUP:.0f}x real time",
            mission / wall >= TARGET_SPEEDUP,
        )
    )
    return rows
