"""What every scenario model is built from: the strict section base, the keys every file has
(name, description, seed), the output section and the trace caps (every key documented in
docs/scenarios.md). The swarm sections are `mascot.swarm.schema`.

A file states what it describes with `kind` (and, for swarms, `strategy`);
`mascot.run.scenarios` dispatches on them. Every model forbids unknown keys, so a typo is an
error naming the key.
"""

from __future__ import annotations

import typing
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

__all__ = [
    "MAX_AGENT_STEPS",
    "MAX_STEPS",
    "NonNegative",
    "OutputConfig",
    "Positive",
    "Range",
    "ScenarioBase",
    "check_run_length",
    "range_of",
]

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


def Range(  # noqa: N802 (a type, as pydantic's own constrained types are spelled)
    low: float,
    high: float,
    unit: str,
    why: str,
    *,
    integer: bool = False,
    open_low: bool = False,
) -> Any:
    """A number with a physical range: [low, high] (`open_low`: (low, high]) in `unit`.

    Out of range is one line naming the range, the unit and `why` (what makes the range:
    the thesis' parameter tables, the hardware, or what the simulation can hold), e.g.
    `simulation.ts_s: must be in (0, 10] s (a control period; ...) (got 1e+308)`. Stated here,
    a bound keeps an extreme value from reaching numpy (an overflow, a huge allocation).
    `docs/scenarios.md` states the same range beside the key (`tests/unit/test_docs.py`).
    """
    shown = f"{'(' if open_low else '['}{low:g}, {high:g}]{' ' + unit if unit else ''}"

    def check(value: float) -> float:
        inside = (value > low if open_low else value >= low) and value <= high
        if not inside:
            raise ValueError(f"must be in {shown} ({why})")
        return value

    return Annotated[
        int if integer else float,
        AfterValidator(check),
        Field(json_schema_extra={"range": [low, high], "open_low": open_low, "unit": unit}),
    ]


def range_of(field_info: Any) -> tuple[float, float, bool] | None:
    """(low, high, open_low) of a field declared with `Range`, also inside `Range(...) | None`
    (None for any other field)."""
    extras = [getattr(field_info, "json_schema_extra", None)]
    for arg in typing.get_args(getattr(field_info, "annotation", None)):
        extras += [getattr(m, "json_schema_extra", None) for m in getattr(arg, "__metadata__", ())]
    for extra in extras:
        if isinstance(extra, dict) and "range" in extra:
            low, high = extra["range"]
            return low, high, extra["open_low"]
    return None


# A swarm run keeps its whole trace in memory: at most this many control steps, and this many
# agent-steps (steps x agents), about 3 GB of trace (docs/scenarios.md).
MAX_STEPS = 2_000_000
MAX_AGENT_STEPS = 20_000_000


def check_run_length(max_time_s: float, ts_s: float, n_agents: int) -> None:
    """ValueError naming `simulation.max_time_s` if the run would not fit the trace caps."""
    steps = max_time_s / ts_s
    limit = min(MAX_STEPS, MAX_AGENT_STEPS / n_agents)
    if steps > limit:
        raise ValueError(
            f"simulation.max_time_s: {max_time_s:g} s at simulation.ts_s = {ts_s:g} s is "
            f"{steps:.3g} steps of {n_agents} agents; a run keeps its trace in memory and may "
            f"have at most {limit:,.0f} steps here (max_time_s <= {limit * ts_s:,.4g} s)"
        )


class _Strict(BaseModel):
    """Base of every scenario section: unknown keys and non-finite numbers are errors."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class OutputConfig(_Strict):
    plots: bool = True
    animate: bool = False


class ScenarioBase(_Strict):
    """Keys every scenario file has, whatever it describes."""

    name: str = "unnamed"
    description: str = ""
    seed: Range(
        0, 1e12, "", "any seed up to 10^12 fits every integer type it reaches", integer=True
    ) = 0
