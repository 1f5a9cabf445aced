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
from mascot.scenarios.schema import Range, ScenarioBase, _Strict

__all__ = [
    "EXACT_TAU_S",
    "EXACT_WINDOW_S",
    "MAX_BATTERIES",
    "MAX_CONVERTER_SAMPLES",
    "MAX_DURATION_S",
    "MAX_SOURCES",
    "MAX_TRACE_BYTES",
    "SENSOR_TAU_SAMPLES",
    "SENSOR_WINDOW_FRACTION",
    "THESIS_GAIN",
    "MicrogridScenario",
]

#: s, longest run: one year (the real-day profiles cover one typical year).
MAX_DURATION_S = 365 * 86400.0
#: bytes, largest trace a run may hold in memory (see `MicrogridScenario.trace_bytes`).
MAX_TRACE_BYTES = 2 * 1024**3
#: Most current-loop samples a converter-plant run may take: 11.6 days at Ts = 1 ms, about
#: 1.5 h of computing at the loop's ~2e5 samples/s (the full day at 1 ms is 8.64e7).
MAX_CONVERTER_SAMPLES = 1_000_000_000
#: Most batteries and RES units of one grid: the dispatch is O(N^2) per step and the graph an
#: N x N matrix (the thesis has N = 5, M = 3).
MAX_BATTERIES = 100
MAX_SOURCES = 100

# The physical ranges (docs/scenarios.md states each beside its key).
Step = Range(1e-6, 3600, "s", "from a 1 MHz current loop to an hourly dispatch; Example 1: 1 s")
Current = Range(1e-3, 1e4, "A", "1 mA to 10 kA, 480 kW at 48 V; Table 8.1: 5-10 A")
Capacity = Range(1e-3, 1e6, "Ah", "1 mAh to 1 MAh, 48 MWh at 48 V; Example 1: 50-250 Ah")
Soc = Range(0, 1, "", "a state of charge is a fraction")
Window = Range(1e-6, 3600, "s", "from 1 us to an hour, and shorter than dT; auto: 1 ms")
BatteryIndex = Range(
    0, MAX_BATTERIES - 1, "", f"a battery index, at most {MAX_BATTERIES} batteries", integer=True
)
Gain = Range(1e-6, 1, "", "g of (8.3); (8.4) asks g <= 1/D_max <= 1, and g cancels out")
Tau = Range(1e-6, 86400, "s", "from one fast current-loop sample to a day; auto: 5 s")
Noise = Range(0, 1e4, "A", "up to 10 kA, the largest current here")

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
    """Validate a value-or-"auto" key with one message (not one per member of the union): a
    number out of its range gets the range's own message, anything else `allowed`."""
    try:
        return handler(value)
    except ValidationError as err:
        if isinstance(value, int | float) and not isinstance(value, bool):
            ranged = [e["msg"] for e in err.errors() if e["type"] == "value_error"]
            if ranged:
                msg = ranged[0].removeprefix("Value error, ")
                raise ValueError(f'{key}: {msg} or "auto" (got {value!r})') from None
        shown = json.dumps(value) if isinstance(value, bool | int | float | str) else repr(value)
        raise ValueError(f"{key}: must be {allowed}, got {shown}") from None


class MicrogridSimulation(_Strict):
    plant: Literal["ideal", "converter"] = "ideal"
    dt_s: Step = 1.0
    duration_s: Range(
        0, MAX_DURATION_S, "s", "one year = 31536000 s; the real days cover a typical year",
        open_low=True,
    ) = 86400.0  # fmt: skip
    record_every: Range(1, 1e9, "samples", "keep one sample in up to a billion", integer=True) = 1

    @model_validator(mode="after")
    def _at_least_one_step(self) -> MicrogridSimulation:
        if self.dt_s > self.duration_s:
            raise ValueError(
                f"simulation.dt_s: must be <= simulation.duration_s ({self.duration_s:g} s), "
                f"got {self.dt_s:g} s: a run is a whole number of steps and needs at least one"
            )
        return self


class Batteries(_Strict):
    capacity_ah: Annotated[list[Capacity], Field(min_length=1, max_length=MAX_BATTERIES)] = [
        50.0, 100.0, 150.0, 200.0, 250.0,
    ]  # fmt: skip
    soc0: Annotated[list[Soc], Field(min_length=1, max_length=MAX_BATTERIES)] = [
        0.9, 0.5, 0.7, 0.8, 0.6,
    ]  # fmt: skip
    max_current_a: Current | None = None

    @model_validator(mode="after")
    def _lengths(self) -> Batteries:
        if len(self.soc0) != len(self.capacity_ah):
            raise ValueError(
                f"grid.batteries.soc0: has {len(self.soc0)} values but "
                f"grid.batteries.capacity_ah has {len(self.capacity_ah)}; give one per battery"
            )
        return self


class Sources(_Strict):
    names: Annotated[list[str], Field(min_length=1, max_length=MAX_SOURCES)] = [
        "pv1", "pv2", "wind",
    ]  # fmt: skip
    max_current_a: Annotated[list[Current], Field(min_length=1, max_length=MAX_SOURCES)] = [
        10.0, 10.0, 5.0,
    ]  # fmt: skip

    @model_validator(mode="after")
    def _lengths(self) -> Sources:
        if len(self.names) != len(self.max_current_a):
            raise ValueError(
                f"grid.sources.max_current_a: has {len(self.max_current_a)} values but "
                f"grid.sources.names has {len(self.names)}; give one rating per source"
            )
        return self


class Grid(_Strict):
    v_nom_v: Range(1, 1500, "V", "a low-voltage DC bus, 12-1500 V; Table 8.1: 48 V") = 48.0
    c_bus_f: Range(
        1e-5, 100, "F", "10 uF of converter capacitors to a 100 F bank; Table 8.1: 20 mF"
    ) = 0.02
    signalling_window_s: Window | Literal["auto"] = "auto"
    mode1_tolerance_a: Range(0, 100, "A", "a dead band of at most 100 A") = 1e-3
    batteries: Batteries = Batteries()
    sources: Sources = Sources()

    @field_validator("signalling_window_s", mode="wrap")
    @classmethod
    def _window(cls, value, handler):
        return _auto_or(value, handler, "grid.signalling_window_s", 'a number > 0 or "auto"')


class Consensus(_Strict):
    graph: Literal["complete", "ring", "line", "custom"] = "complete"
    edges: Annotated[list[tuple[BatteryIndex, BatteryIndex]], Field(max_length=10_000)] = []
    gain: Gain | Literal["auto"] = "auto"
    equal_tolerance: Range(0, 1, "", "a difference of states of charge") = 1e-4
    consensus_tolerance: Range(0, 1, "", "a spread of states of charge", open_low=True) = 0.01

    @field_validator("gain", mode="wrap")
    @classmethod
    def _gain(cls, value, handler):
        return _auto_or(value, handler, "consensus.gain", 'a number > 0 or "auto"')


class Profiles(_Strict):
    source: Literal["real", "synthetic", "surplus", "file"] = "real"
    day_of_year: Range(1, 365, "", "a day of the typical year", integer=True) = 172
    demand_peak_a: Current = 22.0
    file: str = ""

    @field_validator("file")
    @classmethod
    def _relative_to_scenario(cls, value: str, info: ValidationInfo) -> str:
        """A relative path is relative to the scenario file's folder (when loaded from one),
        or to the current directory when it was given with --set; made absolute without
        following links (a link loop is the reader's to report)."""
        context = info.context or {}
        base = context.get("base_dir")
        if "profiles.file" in context.get("set_keys", ()):
            base = Path.cwd()
        if value and base is not None and not Path(value).is_absolute():
            return os.path.abspath(Path(base) / value)
        return value


class VoltageRegulation(_Strict):
    enabled: bool | Literal["auto"] = "auto"
    tau_s: Tau | Literal["auto"] = "auto"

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
    gain_a: (
        Range(1e-3, 1e4, "A/unit duty", "1 mA to 10 kA per unit duty; the fast filter's 25") | None
    ) = None
    kp: Range(0, 100, "1/A", "Example 3: 0.001; at 100, 10 mA of error saturates the duty") = 0.001
    ki: Range(0, 1e6, "1/(A s)", "Example 3: 40; at 1e6, 1 uAs of error saturates the duty") = 40.0
    sign_interlock: bool = True


class Sensors(_Strict):
    """What the controller reads of the bus voltage and the currents (`mascot.models.sensors`)."""

    enabled: bool = False
    bits: Range(1, 24, "bits", "a 24-bit ADC is the finest there is", integer=True) = 12
    voltage_full_scale_v: Range(1, 3000, "V", "above the bus voltage, twice 1500 V at most") = 60.0
    voltage_noise_v: Range(0, 100, "V", "a standard deviation up to 100 V") = 0.005
    voltage_offset_v: Range(0, 100, "V", "a standard deviation up to 100 V") = 0.03
    current_full_scale_a: Range(1e-3, 1e5, "A", "1 mA to 100 kA") = 25.0
    current_noise_a: Noise = 0.01
    current_offset_a: Noise = 0.02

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
        the step's end: deadbeat) and 50 Ts on the converter plant. With exact readings and a
        step so long that 5 s would be faster than that (dT > 5 s), it takes that instead.
        """
        reg = self.voltage_regulation
        on = self.sensors.enabled if reg.enabled == "auto" else reg.enabled
        if not on:
            return None
        if reg.tau_s != "auto":
            return float(reg.tau_s)
        if self.simulation.plant == "ideal":
            deadbeat = self.simulation.dt_s - self.signalling_window_s()
        else:
            deadbeat = SENSOR_TAU_SAMPLES * self.simulation.dt_s
        if not self.sensors.enabled:  # 5 s, unless the step is so long that 5 s is unstable
            return max(EXACT_TAU_S, deadbeat)
        return deadbeat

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
    def _samples_fit(self) -> MicrogridScenario:
        sim = self.simulation
        if sim.plant == "converter" and self.steps() > MAX_CONVERTER_SAMPLES:
            raise ValueError(
                f"simulation.duration_s: {sim.duration_s:g} s at simulation.dt_s = {sim.dt_s:g} s "
                f"is {self.steps():.3g} current-loop samples; at most {MAX_CONVERTER_SAMPLES:.0e} "
                f"(about 1.5 h of computing; duration_s <= {MAX_CONVERTER_SAMPLES * sim.dt_s:g} s "
                "here)"
            )
        return self

    @model_validator(mode="after")
    def _voltage_loop_stable(self) -> MicrogridScenario:
        """The voltage loop corrects a = (dT - window) / tau of the bus deviation each step of
        the ideal plant (unstable for a >= 2), and Ts / tau each sample of the converter
        plant, through a current loop that takes a few samples (limit cycles for tau < 1.5 Ts):
        both refused before they blow the bus up."""
        tau = self.voltage_tau_s()
        if tau is None:
            return self
        sim = self.simulation
        auto = " (auto)" if self.voltage_regulation.tau_s == "auto" else ""
        if sim.plant == "ideal":
            least = (sim.dt_s - self.signalling_window_s()) / 2
            if tau <= least:
                raise ValueError(
                    f"voltage_regulation.tau_s: must be > (simulation.dt_s - signalling window) "
                    f"/ 2 = {least:g} s on the ideal plant, got {tau:g} s{auto}: the loop "
                    f"corrects (dT - window) / tau of the bus deviation each step, and from 2 on "
                    f"the deviation grows"
                )
        elif tau < 2 * sim.dt_s:
            raise ValueError(
                f"voltage_regulation.tau_s: must be >= 2 simulation.dt_s = {2 * sim.dt_s:g} s on "
                f"the converter plant, got {tau:g} s{auto}: the voltage loop acts through the "
                f"current loops, which take a few samples; faster, the bus rings for ever"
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
