"""What every scenario model is built from: the strict section base, the keys every file has
(name, description, seed), the output section and the trace caps (every key documented in
docs/scenarios.md). The swarm sections are `mascot.swarm.schema`.

A file states what it describes with `kind` (and, for swarms, `strategy`);
`mascot.run.scenarios` dispatches on them. Every model forbids unknown keys, so a typo is an
error naming the key.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "MAX_AGENT_STEPS",
    "MAX_STEPS",
    "NonNegative",
    "OutputConfig",
    "Positive",
    "ScenarioBase",
    "check_run_length",
]

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]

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
            f"have at most {limit:,.0f} steps here (max_time_s <= {limit * ts_s:,.0f} s)"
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
    seed: Annotated[int, Field(ge=0)] = 0
