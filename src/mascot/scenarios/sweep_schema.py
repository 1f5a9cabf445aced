"""Sweep files: one base scenario, keys to vary, seeds per point (`kind = "sweep"`).

`mascot sweep` runs every combination of the `vary` values (a product), each with `seeds`
runs whose seeds are spawned from `SeedSequence(seed)`, and reduces them to mean and std per
point. `vary` and `set` are TOML tables whose dotted keys are scenario keys; they are
flattened to dotted strings before validation. Keys are documented in docs/scenarios.md.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field

from mascot.scenarios.schema import ScenarioBase

__all__ = ["MAX_RUNS", "MAX_SEEDS", "SweepFile"]

# Caps, checked from the file alone before a run is planned (`mascot.run.sweep.load_sweep`):
# they refuse a typo such as `seeds = 1000000` at once, where it would otherwise hang while
# the plan is built. A sweep validates and checks every run's scenario before the first one
# starts and holds all of them in memory: measured at 15-20 ms and 5-60 kB per run (ch. 6
# and ch. 8 runs; a run that reads a profile CSV carries its contents), so 20,000 runs take
# about 6 minutes and up to 1.2 GB to plan, and at the few seconds a run of the shipped
# sweeps takes, a day on two cores. That is 16 times the thesis' 1,200-run Monte Carlo
# studies; a larger study is split into several sweep files. 10,000 seeds put the standard
# error of a point's mean at 1 % of its spread; more seeds refine nothing a table shows.
MAX_SEEDS = 10_000  # runs per point
MAX_RUNS = 20_000  # points x seeds


class SweepFile(ScenarioBase):
    kind: Literal["sweep"] = "sweep"
    base: Annotated[str, Field(min_length=1)]  # shipped name, or a path relative to the file
    vary: dict[str, Annotated[list[Any], Field(min_length=1)]] = {}  # dotted key -> values
    seeds: Annotated[int, Field(ge=1)] = 1  # runs per point, at most MAX_SEEDS
    set: dict[str, Any] = {}  # dotted key -> value, fixed for every run
    metrics: Annotated[list[Annotated[str, Field(min_length=1)]], Field(min_length=1)] | None = (
        None  # dotted metrics keys to aggregate (default: every numeric scalar)
    )
