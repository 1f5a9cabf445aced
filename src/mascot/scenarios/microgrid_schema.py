"""Scenario files of the islanded DC microgrid (thesis ch. 8): `kind = "microgrid"`.

Every key is documented in docs/scenarios.md. Checks that need several keys (list lengths, the
consensus gain against the graph's maximum degree, a connected graph) are model validators
whose messages start with the key they are about.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, ValidationInfo, field_validator, model_validator

from mascot.communication.graphs import (
    adjacency_from_edges,
    complete_graph,
    is_connected,
    line_graph,
    max_degree,
    ring_graph,
)
from mascot.scenarios.schema import NonNegative, Positive, ScenarioBase, _Strict

__all__ = ["MicrogridScenario"]

Fraction = Annotated[float, Field(ge=0, le=1)]


class MicrogridSimulation(_Strict):
    plant: Literal["ideal", "converter"] = "ideal"
    dt_s: Positive = 1.0
    duration_s: Positive = 86400.0
    record_every: Annotated[int, Field(ge=1)] = 1


class Batteries(_Strict):
    capacity_ah: Annotated[list[Positive], Field(min_length=1)] = [50.0, 100.0, 150.0, 200.0, 250.0]
    soc0: Annotated[list[Fraction], Field(min_length=1)] = [0.9, 0.5, 0.7, 0.8, 0.6]
    max_current_a: Positive | None = None

    @model_validator(mode="after")
    def _lengths(self) -> Batteries:
        if len(self.soc0) != len(self.capacity_ah):
            raise ValueError(
                f"soc0: has {len(self.soc0)} values but capacity_ah has {len(self.capacity_ah)}"
            )
        return self


class Sources(_Strict):
    names: Annotated[list[str], Field(min_length=1)] = ["pv1", "pv2", "wind"]
    max_current_a: Annotated[list[Positive], Field(min_length=1)] = [10.0, 10.0, 5.0]

    @model_validator(mode="after")
    def _lengths(self) -> Sources:
        if len(self.names) != len(self.max_current_a):
            raise ValueError(
                f"max_current_a: has {len(self.max_current_a)} values but names has "
                f"{len(self.names)}"
            )
        return self


class Grid(_Strict):
    v_nom_v: Positive = 48.0
    c_bus_f: Positive = 0.02
    signalling_window_s: Positive = 1e-3
    mode1_tolerance_a: NonNegative = 1e-3
    batteries: Batteries = Batteries()
    sources: Sources = Sources()


class Consensus(_Strict):
    graph: Literal["complete", "ring", "line", "custom"] = "complete"
    edges: list[tuple[int, int]] = []
    gain: Positive = 0.2
    equal_tolerance: NonNegative = 1e-4
    consensus_tolerance: Positive = 0.01


class Profiles(_Strict):
    source: Literal["real", "synthetic", "surplus", "file"] = "real"
    day_of_year: Annotated[int, Field(ge=1, le=365)] = 172
    demand_peak_a: Positive = 22.0
    file: str = ""

    @field_validator("file")
    @classmethod
    def _relative_to_scenario(cls, value: str, info: ValidationInfo) -> str:
        """A relative path is relative to the scenario file's folder (when loaded from one)."""
        base = (info.context or {}).get("base_dir")
        if value and base is not None and not Path(value).is_absolute():
            return str((Path(base) / value).resolve())
        return value


class VoltageRegulation(_Strict):
    enabled: bool = False
    tau_s: Positive = 5.0


class Converter(_Strict):
    filter: Literal["fast", "thesis_slow"] = "fast"
    gain_a: Positive | None = None
    kp: NonNegative = 0.001
    ki: NonNegative = 40.0
    sign_interlock: bool = True


class MicrogridOutput(_Strict):
    plots: bool = True


class MicrogridScenario(ScenarioBase):
    """Islanded DC microgrid with SoC consensus of backup batteries, thesis ch. 8."""

    kind: Literal["microgrid"] = "microgrid"
    simulation: MicrogridSimulation = MicrogridSimulation()
    grid: Grid = Grid()
    consensus: Consensus = Consensus()
    profiles: Profiles = Profiles()
    voltage_regulation: VoltageRegulation = VoltageRegulation()
    converter: Converter = Converter()
    output: MicrogridOutput = MicrogridOutput()

    def adjacency(self) -> np.ndarray:
        """Adjacency of the batteries' communication graph (consensus.graph)."""
        n = len(self.grid.batteries.capacity_ah)
        if self.consensus.graph == "custom":
            return adjacency_from_edges(n, self.consensus.edges)
        builders = {"complete": complete_graph, "ring": ring_graph, "line": line_graph}
        return builders[self.consensus.graph](n)

    @model_validator(mode="after")
    def _graph(self) -> MicrogridScenario:
        n = len(self.grid.batteries.capacity_ah)
        kind = self.consensus.graph
        if kind == "ring" and n < 3:
            raise ValueError(f"consensus.graph: a ring needs >= 3 batteries, got {n}")
        if kind == "custom":
            bad = [e for e in self.consensus.edges if not (0 <= e[0] < n and 0 <= e[1] < n)]
            if bad or any(i == j for i, j in self.consensus.edges):
                raise ValueError(
                    f"consensus.edges: pairs of distinct battery indices in 0..{n - 1}"
                )
        adjacency = self.adjacency()
        if n > 1 and not is_connected(adjacency):
            raise ValueError(
                f"consensus.graph: the communication graph must be connected ({kind}, {n} nodes)"
            )
        d_max = max_degree(adjacency) if n > 1 else 1.0
        if self.consensus.gain > 1.0 / d_max + 1e-12:
            raise ValueError(
                f"consensus.gain: must satisfy 0 < g <= 1/D_max = {1.0 / d_max:.4g} (8.4) for "
                f"this graph, got {self.consensus.gain}"
            )
        return self
