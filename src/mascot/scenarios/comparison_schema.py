"""Comparison files: several scenarios flown on the same ground (`kind = "comparison"`).

`mascot compare` loads every listed scenario (relative to the comparison file), applies its own
`set` overrides and then the command line's, and refuses to run unless the sections named in
`same` are identical in every resolved scenario: a comparison is only fair on the same path,
bandwidth field and altitude range. Keys are documented in docs/scenarios.md.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from mascot.scenarios.schema import ScenarioBase, _Strict

__all__ = ["ComparedRun", "ComparisonFile", "SHAREABLE"]

SHAREABLE = ("seed", "area", "bandwidth", "altitude", "camera", "path")


class ComparedRun(_Strict):
    label: Annotated[str, Field(min_length=1)]
    scenario: str  # a scenario file, relative to the comparison file
    set: list[str] = []  # overrides, as for --set


class ComparisonFile(ScenarioBase):
    kind: Literal["comparison"] = "comparison"
    same: list[Literal["seed", "area", "bandwidth", "altitude", "camera", "path"]] = list(SHAREABLE)
    sample_s: Annotated[float, Field(gt=0)] = 0.1  # CP(t) and coverage sampling period
    runs: Annotated[list[ComparedRun], Field(min_length=2)]
