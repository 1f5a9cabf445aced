"""Agents as processes over Zenoh (issue 21), measured by `mascot bench`.

- a lockstep step over Zenoh against in-process for experiment C with N = 8 (the same
  mission, one world and eight agent processes on loopback): the target is that the launched
  swarm still runs faster than real time on this 2-core machine;
- the round trip of one agent call over Zenoh (`schedule`: a few bytes each way, so the
  middleware's latency and not the NMPC), median and p99.
Skipped (no rows) without the extra mascot[zenoh].
"""

from __future__ import annotations

import importlib.util
import tempfile
from pathlib import Path

import numpy as np

from mascot.benchmarks import BenchRow
from mascot.scenarios.files import EXPERIMENTS_DIR

N = 8


def benchmarks(quick: bool = False) -> list[BenchRow]:
    if importlib.util.find_spec("zenoh") is None:
        return []
    from mascot.run.launch import Launch
    from mascot.run.pipeline import run_scenario
    from mascot.run.scenarios import load_scenario

    path = EXPERIMENTS_DIR / "ch6_expC_n5.toml"
    sets = [f"swarm.n_agents={N}", f"path.laps={0.1 if quick else 0.3}"]
    with tempfile.TemporaryDirectory() as tmp:
        here = run_scenario(load_scenario(path, sets), Path(tmp) / "here", plots=False)
        launch = Launch(path, sets, Path(tmp) / "launched", plots=False)
        launched = launch.run()
    wall_here = here.metrics["wall_time_s"]
    wall = launched.metrics["wall_time_s"]
    sim = launched.metrics["mission_time_s"]
    trips = 1e3 * np.concatenate([p.call_s["schedule"] for p in launch.proxies])
    return [
        BenchRow(
            f"lockstep over Zenoh, experiment C, N = {N} (a world and {N} agent processes on "
            "loopback), against the same mission in one process",
            f"wall {wall:.1f} s ({sim / wall:.1f}x real time)",
            f"in-process {wall_here:.1f} s",
            wall / wall_here,
            "faster than real time",
            sim > wall,
        ),
        BenchRow(
            "round trip of one agent call over Zenoh (schedule: bytes, not the NMPC), loopback",
            f"median {np.median(trips):.3f} ms, p99 {np.percentile(trips, 99):.3f} ms",
            f"Ts {1e3 * 0.1:.0f} ms",
            float(np.median(trips)) / 100.0,
            "-",
            True,
        ),
    ]
