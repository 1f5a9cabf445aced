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

__all__ = ["SweepFile"]


class SweepFile(ScenarioBase):
    kind: Literal["sweep"] = "sweep"
    base: Annotated[str, Field(min_length=1)]  # shipped name, or a path relative to the file
    vary: dict[str, Annotated[list[Any], Field(min_length=1)]] = {}  # dotted key -> values
    seeds: Annotated[int, Field(ge=1)] = 1  # runs per point
    set: dict[str, Any] = {}  # dotted key -> value, fixed for every run
    metrics: Annotated[list[Annotated[str, Field(min_length=1)]], Field(min_length=1)] | None = (
        None  # dotted metrics keys to aggregate (default: every numeric scalar)
    )
