"""Scenario files of the islanded DC microgrid (thesis ch. 8): `kind = "microgrid"`.

Every key is documented in docs/scenarios.md. Checks that need several keys (list lengths, the
consensus gain against the graph's maximum degree, a connected graph, the step against the
duration, the size of the trace) are model validators whose messages start with the full
dotted key they are about.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import (
    Field,
    ValidationError,
    ValidationInfo,
    ValidatorFunctionWrapHandler,
    field_validator,
    model_validator,
)

from mascot.communication.graphs import (
    adjacency_from_edges,
    complete_graph,
    is_connected,
    line_graph,
    max_degree,
    ring_graph,
)
from mascot.models.sensors import SensorParams
from mascot.scenarios.schema import NonNegative, Positive, ScenarioBase, _Strict

__all__ = [
    "EXACT_TAU_S",
    "EXACT_WINDOW_S",
    "MAX_DURATION_S",
    "MAX_TRACE_BYTES",
    "SENSOR_TAU_SAMPLES",
    "SENSOR_WINDOW_FRACTION",
    "THESIS_GAIN",
    "MicrogridScenario",
]

Fraction = Annotated[float, Field(ge=0, le=1)]

#: s, longest run: one year (the real-day profiles cover one typical year).
MAX_DURATION_S = 365 * 86400.0
#: bytes, largest trace a run may hold in memory (see `MicrogridScenario.trace_bytes`).
MAX_TRACE_BYTES = 2 * 1024**3
#: g of Example 1; `consensus.gain = "auto"` uses it when (8.4) admits it.
THESIS_GAIN = 0.2
#: s, `grid.signalling_window_s = "auto"` with exact readings (the estimate is exact; the
#: bus moves by window / C_bus per ampere of load change during the window).
EXACT_WINDOW_S = 1e-3
#: `grid.signalling_window_s = "auto"` with sensors: this fraction of dT. The estimate's
#: voltage term carries C_bus / window times the voltage readings' error (20 A/V at 1 ms,
#: 2 A/V at 10 ms) while the bus moves window / C_bus per ampere of load change during the
#: window (0.05 V/A at 1 ms, 0.5 V/A at 10 ms); docs/thesis-notes.md has the numbers.
SENSOR_WINDOW_FRACTION = 0.01
#: s, `voltage_regulation.tau_s = "auto"` with exact readings.
EXACT_TAU_S = 5.0
#: `voltage_regulation.tau_s = "auto"` with sensors on the converter plant, in samples Ts.
SENSOR_TAU_SAMPLES = 50


def _auto_or(value, handler: ValidatorFunctionWrapHandler, key: str, allowed: str):
    """Validate a value-or-"auto" key with one message (not one per member of the union)."""
    try:
        return handler(value)
    except ValidationError:
        shown = json.dumps(value) if isinstance(value, bool | int | float | str) else repr(value)
        raise ValueError(f"{key}: must be {allowed}, got {shown}") from None


class MicrogridSimulation(_Strict):
    plant: Literal["ideal", "converter"] = "ideal"
    dt_s: Positive = 1.0
    duration_s: Annotated[float, Field(gt=0, le=MAX_DURATION_S)] = 86400.0
    record_every: Annotated[int, Field(ge=1)] = 1

    @model_validator(mode="after")
    def _at_least_one_step(self) -> MicrogridSimulation:
        if self.dt_s > self.duration_s:
            raise ValueError(
                f"simulation.dt_s: must be <= simulation.duration_s ({self.duration_s:g} s), "
                f"got {self.dt_s:g} s: a run is a whole number of steps and needs at least one"
            )
        return self


class Batteries(_Strict):
    capacity_ah: Annotated[list[Positive], Field(min_length=1)] = [50.0, 100.0, 150.0, 200.0, 250.0]
    soc0: Annotated[list[Fraction], Field(min_length=1)] = [0.9, 0.5, 0.7, 0.8, 0.6]
    max_current_a: Positive | None = None

    @model_validator(mode="after")
    def _lengths(self) -> Batteries:
        if len(self.soc0) != len(self.capacity_ah):
            raise ValueError(
                f"grid.batteries.soc0: has {len(self.soc0)} values but "
                f"grid.batteries.capacity_ah has {len(self.capacity_ah)}; give one per battery"
            )
        return self


class Sources(_Strict):
    names: Annotated[list[str], Field(min_length=1)] = ["pv1", "pv2", "wind"]
    max_current_a: Annotated[list[Positive], Field(min_length=1)] = [10.0, 10.0, 5.0]

    @model_validator(mode="after")
    def _lengths(self) -> Sources:
        if len(self.names) != len(self.max_current_a):
            raise ValueError(
                f"grid.sources.max_current_a: has {len(self.max_current_a)} values but "
                f"grid.sources.names has {len(self.names)}; give one rating per source"
            )
        return self


class Grid(_Strict):
    v_nom_v: Positive = 48.0
    c_bus_f: Positive = 0.02
    signalling_window_s: Positive | Literal["auto"] = "auto"
    mode1_tolerance_a: NonNegative = 1e-3
    batteries: Batteries = Batteries()
    sources: Sources = Sources()

    @field_validator("signalling_window_s", mode="wrap")
    @classmethod
    def _window(cls, value, handler):
        return _auto_or(value, handler, "grid.signalling_window_s", 'a number > 0 or "auto"')


class Consensus(_Strict):
    graph: Literal["complete", "ring", "line", "custom"] = "complete"
    edges: list[tuple[int, int]] = []
    gain: Positive | Literal["auto"] = "auto"
    equal_tolerance: NonNegative = 1e-4
    consensus_tolerance: Positive = 0.01

    @field_validator("gain", mode="wrap")
    @classmethod
    def _gain(cls, value, handler):
        return _auto_or(value, handler, "consensus.gain", 'a number > 0 or "auto"')


class Profiles(_Strict):
    source: Literal["real", "synthetic", "surplus", "file"] = "real"
    day_of_year: Annotated[int, Field(ge=1, le=365)] = 172
    demand_peak_a: Positive = 22.0
    file: str = ""

    @field_validator("file")
    @classmethod
    def _relative_to_scenario(cls, value: str, info: ValidationInfo) -> str:
        """A relative path is relative to the scenario file's folder (when loaded from one);
        made absolute without following links (a link loop is the reader's to report)."""
        base = (info.context or {}).get("base_dir")
        if value and base is not None and not Path(value).is_absolute():
            return os.path.abspath(Path(base) / value)
        return value


class VoltageRegulation(_Strict):
    enabled: bool | Literal["auto"] = "auto"
    tau_s: Positive | Literal["auto"] = "auto"

    @field_validator("enabled", mode="wrap")
    @classmethod
    def _enabled(cls, value, handler):
        return _auto_or(value, handler, "voltage_regulation.enabled", 'true, false or "auto"')

    @field_validator("tau_s", mode="wrap")
    @classmethod
    def _tau(cls, value, handler):
        return _auto_or(value, handler, "voltage_regulation.tau_s", 'a number > 0 or "auto"')


class Converter(_Strict):
    filter: Literal["fast", "slow"] = "fast"
    gain_a: Positive | None = None
    kp: NonNegative = 0.001
    ki: NonNegative = 40.0
    sign_interlock: bool = True


class Sensors(_Strict):
    """What the controller reads of the bus voltage and the currents (`mascot.models.sensors`)."""

    enabled: bool = False
    bits: Annotated[int, Field(ge=1, le=24)] = 12
    voltage_full_scale_v: Positive = 60.0
    voltage_noise_v: NonNegative = 0.005
    voltage_offset_v: NonNegative = 0.03
    current_full_scale_a: Positive = 25.0
    current_noise_a: NonNegative = 0.01
    current_offset_a: NonNegative = 0.02

    def params(self) -> SensorParams:
        """The sensor model of this section."""
        return SensorParams(**self.model_dump(exclude={"enabled"}))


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
    sensors: Sensors = Sensors()
    output: MicrogridOutput = MicrogridOutput()

    def gain(self) -> float:
        """g of (8.3), (8.10): `consensus.gain`, or for "auto" the thesis' 0.2 when (8.4)
        admits it for this graph and the largest admissible 1/D_max otherwise."""
        if self.consensus.gain != "auto":
            return float(self.consensus.gain)
        return min(THESIS_GAIN, 1.0 / self._d_max())

    def signalling_window_s(self) -> float:
        """s, the ideal plant's signalling window: `grid.signalling_window_s`, or for "auto"
        1 ms with exact readings and a hundredth of dT with sensors."""
        if self.grid.signalling_window_s != "auto":
            return float(self.grid.signalling_window_s)
        if self.sensors.enabled:
            return SENSOR_WINDOW_FRACTION * self.simulation.dt_s
        return EXACT_WINDOW_S

    def voltage_tau_s(self) -> float | None:
        """s, time constant of the voltage-regulation loop, None when it is off.

        "auto" enables it exactly when the sensors are on (their offsets would otherwise
        ramp the bus without bound) and picks tau = 5 s with exact readings; with sensors
        dT - window on the ideal plant (the deviation read at the window's end is gone at
        the step's end: deadbeat) and 50 Ts on the converter plant.
        """
        reg = self.voltage_regulation
        on = self.sensors.enabled if reg.enabled == "auto" else reg.enabled
        if not on:
            return None
        if reg.tau_s != "auto":
            return float(reg.tau_s)
        if not self.sensors.enabled:
            return EXACT_TAU_S
        if self.simulation.plant == "ideal":
            return self.simulation.dt_s - self.signalling_window_s()
        return SENSOR_TAU_SAMPLES * self.simulation.dt_s

    def _d_max(self) -> float:
        n = len(self.grid.batteries.capacity_ah)
        return max_degree(self.adjacency()) if n > 1 else 1.0

    def steps(self) -> int:
        """Number of steps (ideal plant) or current-loop samples (converter plant)."""
        return int(round(self.simulation.duration_s / self.simulation.dt_s))

    def trace_bytes(self) -> int:
        """Bytes the run's trace takes in memory: kept samples x (3 N + 3 M + 10) float64
        values (states, currents, references, records), plus the pre-drawn sensor noise of
        the ideal plant (2 + M + N per step)."""
        n, m = len(self.grid.batteries.capacity_ah), len(self.grid.sources.names)
        sim = self.simulation
        kept = self.steps() if sim.plant == "ideal" else -(-self.steps() // sim.record_every)
        per_sample = 3 * n + 3 * m + 10
        if self.sensors.enabled and sim.plant == "ideal":
            per_sample += 2 + m + n
        return 8 * kept * per_sample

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
        d_max = self._d_max()
        if self.consensus.gain != "auto" and self.consensus.gain > 1.0 / d_max + 1e-12:
            raise ValueError(
                f"consensus.gain: must satisfy 0 < g <= 1/D_max = {1.0 / d_max:.4g} (8.4) for "
                f"this graph, got {self.consensus.gain}"
            )
        return self

    @model_validator(mode="after")
    def _trace_fits(self) -> MicrogridScenario:
        size = self.trace_bytes()
        if size > MAX_TRACE_BYTES:
            sim = self.simulation
            fix = "simulation.dt_s" if sim.plant == "ideal" else "simulation.record_every"
            raise ValueError(
                f"simulation.duration_s: {sim.duration_s:g} s at simulation.dt_s = {sim.dt_s:g} s "
                f"would keep a {size / 1024**3:.3g} GiB trace in memory; at most "
                f"{MAX_TRACE_BYTES / 1024**3:g} GiB is allowed: shorten it or raise {fix}"
            )
        return self

    @model_validator(mode="after")
    def _window_in_step(self) -> MicrogridScenario:
        window = self.signalling_window_s()
        if self.simulation.plant == "ideal" and window >= self.simulation.dt_s:
            auto = " (auto)" if self.grid.signalling_window_s == "auto" else ""
            raise ValueError(
                f"grid.signalling_window_s: must be shorter than simulation.dt_s "
                f"({self.simulation.dt_s:g} s), got {window:g} s{auto}: the window is the "
                f"start of each step, before the new currents are set"
            )
        return self

    @model_validator(mode="after")
    def _sensor_range(self) -> MicrogridScenario:
        if self.sensors.enabled and self.sensors.voltage_full_scale_v <= self.grid.v_nom_v:
            raise ValueError(
                f"sensors.voltage_full_scale_v: must exceed grid.v_nom_v = {self.grid.v_nom_v:g} V "
                f"(the sensor reads 0..full scale), got {self.sensors.voltage_full_scale_v:g}"
            )
        return self
