"""Wire a microgrid scenario (profiles, graph, sensors, converter loop) into a `MicrogridRun`;
run it into a MicrogridResult."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from mascot.controllers.consensus import DispatchParams
from mascot.controllers.current_loop import check_pi_stability
from mascot.controllers.pi import PIGains
from mascot.environment.profile_csv import load_profile_csv
from mascot.environment.profiles import DayProfiles
from mascot.environment.real_day import real_day
from mascot.environment.synthetic_days import surplus_day, synthetic_day
from mascot.errors import ConfigError
from mascot.models.converter import (
    FAST_FILTER,
    SLOW_FILTER,
    dc_gain_a,
    discrete_converter_ss,
)
from mascot.models.sensors import SensorNoise, quantise
from mascot.systems.microgrid.loops import (
    CIRCULATION_EPS_A,
    ERROR_HISTOGRAM,
    Bus,
    ConverterRecords,
    ConverterState,
    CurrentLoop,
    ProfileKnots,
    Sensors,
    simulate_converter,
    simulate_ideal,
)
from mascot.systems.microgrid.result import MicrogridResult, to_record
from mascot.systems.microgrid.schema import MicrogridScenario

__all__ = [
    "MAX_PROFILE_A",
    "MicrogridRun",
    "build_microgrid",
    "build_profiles",
    "converter_setup",
    "histogram_percentile",
]

# Chunk of a converter-level run between two progress updates, s of simulated time, and at
# most this many samples (each chunk draws its sensor noise and its records at once).
_CHUNK_S = 600.0
_CHUNK_SAMPLES = 600_000
# A, largest load current a profile file may ask for (ten times the largest rating allowed).
MAX_PROFILE_A = 1e5
# Battery references are kept this far inside the converter's reachable current range, so the
# PI loop is not asked for a current it can only reach in saturation.
_RANGE_MARGIN = 0.95


def _csv_profiles(sc: MicrogridScenario) -> DayProfiles:
    src, path = sc.grid.sources, sc.profiles.file
    if not path:
        raise ConfigError("profiles.file: a CSV path is required when profiles.source = 'file'")
    try:
        prof = load_profile_csv(
            Path(path), res_max_a=dict(zip(src.names, src.max_current_a, strict=True))
        )
    except ConfigError as err:  # about the file's content: name the key, then the file
        detail = str(err)
        for prefix in (f"path: profile CSV {str(Path(path))!r}: ", f"{Path(path).name}: "):
            detail = detail.removeprefix(prefix)
        detail = detail.removeprefix("profiles.")
        raise ConfigError(f"profiles.file: {path}: {detail}") from None
    peak = float(np.max(prof.demand_knots_a))
    if peak > MAX_PROFILE_A:  # the sources are bounded by their ratings already
        at = float(prof.knots_s[int(np.argmax(prof.demand_knots_a))])
        raise ConfigError(
            f"profiles.file: {path}: column demand_a reaches {peak:g} A at time_s = {at:g}; a "
            f"load of at most {MAX_PROFILE_A:g} A (100 kA) is allowed"
        )
    return prof


def build_profiles(sc: MicrogridScenario) -> DayProfiles:
    """The day's load and available RES currents the scenario asks for."""
    src = sc.grid.sources
    p = sc.profiles
    dur = sc.simulation.duration_s
    if p.source == "file":
        return _csv_profiles(sc)
    if src.names != ["pv1", "pv2", "wind"]:
        raise ConfigError(
            "grid.sources.names: the built-in profiles provide ['pv1', 'pv2', 'wind']; "
            "use profiles.source = 'file' for other sources"
        )
    pv, wind = src.max_current_a[:2], src.max_current_a[2]
    if p.source == "real":
        return real_day(
            duration_s=dur,
            day_of_year=p.day_of_year,
            pv_max_a=pv,
            wind_max_a=wind,
            demand_peak_a=p.demand_peak_a,
        )
    if p.source == "synthetic":  # the night-time base load is 30 % of the peak
        return synthetic_day(
            duration_s=dur,
            pv_max_a=pv,
            wind_max_a=wind,
            demand_base_a=0.3 * p.demand_peak_a,
            demand_peak_a=p.demand_peak_a,
            seed=sc.seed,
        )
    return surplus_day(duration_s=dur, pv_max_a=pv, wind_max_a=wind, seed=sc.seed)


def _checked_profiles(sc: MicrogridScenario) -> DayProfiles:
    prof = build_profiles(sc)
    if prof.span_s < sc.simulation.duration_s - 1e-9:
        raise ConfigError(
            f"simulation.duration_s: {sc.simulation.duration_s:g} s is longer than the "
            f"profiles, which cover only {prof.span_s:g} s"
        )
    return prof


def converter_setup(sc: MicrogridScenario):
    """The converter, PI gains and loop report of a converter-plant scenario.

    Raises ConfigError (via `check_pi_stability`) when the PI makes the current loop unstable.
    """
    base = FAST_FILTER if sc.converter.filter == "fast" else SLOW_FILTER
    params = replace(base, gain_a=sc.converter.gain_a or base.gain_a)
    gains = PIGains(kp=sc.converter.kp, ki=sc.converter.ki, ts=sc.simulation.dt_s)
    return params, gains, check_pi_stability(params, gains)


@dataclass(frozen=True)
class MicrogridRun:
    """A microgrid scenario checked, its day's profiles built: `run` simulates the day with
    the plant the scenario names (ideal converters, or converter + PI)."""

    scenario: MicrogridScenario
    profiles: DayProfiles

    @property
    def horizon_s(self) -> float:
        return self.scenario.simulation.duration_s

    def run(self, progress: Callable[[float, float], None] | None = None) -> MicrogridResult:
        run = _run_converter if self.scenario.simulation.plant == "converter" else _run_ideal
        return run(self.scenario, self.profiles, progress)


def build_microgrid(sc: MicrogridScenario) -> MicrogridRun:
    """Every check beyond the schema (the profiles load, are valid and cover the duration;
    the current loop is stable on the converter plant), then the run."""
    prof = _checked_profiles(sc)
    if sc.simulation.plant == "converter":
        converter_setup(sc)
    return MicrogridRun(sc, prof)


def _circulating_steps(i_batt: np.ndarray) -> int:
    return int(
        np.sum((i_batt.max(axis=1) > CIRCULATION_EPS_A) & (i_batt.min(axis=1) < -CIRCULATION_EPS_A))
    )


def histogram_percentile(hist: np.ndarray, q: float, maximum: float) -> float:
    """The q-th percentile (0..100) of |estimate - load| from an `ERROR_HISTOGRAM` count.

    Returns the geometric centre of the bin holding it (within 1.2 % of the true value), 0
    for the bin below the histogram's floor (1 nA), and never more than `maximum`.
    """
    lo, per_decade, _ = ERROR_HISTOGRAM
    total = hist.sum()
    if total == 0:
        return 0.0
    b = int(np.searchsorted(np.cumsum(hist), q / 100.0 * total))
    if b == 0:
        return 0.0
    return float(min(lo * 10.0 ** ((b - 0.5) / per_decade), maximum))


def _sensors(
    sc: MicrogridScenario, n_currents: int, voltage_readings: int
) -> tuple[SensorNoise | None, Sensors]:
    """The seeded sensor draws (None when off) and the loops' `Sensors`, with no noise rows
    yet (`voltage_readings` + `n_currents` columns)."""
    empty = np.zeros((0, voltage_readings + n_currents))
    if not sc.sensors.enabled:
        return None, Sensors(False, empty, np.zeros(1 + n_currents), 0.0, 1.0, 0.0, 1.0, 1)
    params = sc.sensors.params()
    noise = SensorNoise(params, n_currents, sc.seed)
    return noise, Sensors(True, empty, noise.offsets, *params.quantiser())


def _loop_inputs(
    sc: MicrogridScenario, prof: DayProfiles, i_limit: float
) -> tuple[ProfileKnots, DispatchParams, Bus]:
    """The day, the controller and the bus as the compiled loops take them; every battery's
    current is bounded by `i_limit` A."""
    grid = sc.grid
    profile = ProfileKnots(
        np.asarray(prof.knots_s, dtype=float),
        np.ascontiguousarray(np.asarray(prof.demand_knots_a, dtype=float)[:, None]),
        np.ascontiguousarray(np.asarray(prof.res_knots_a, dtype=float)),
    )
    cap = np.asarray(grid.batteries.capacity_ah, dtype=float)
    ctrl = DispatchParams(
        capacity_ah=cap,
        adjacency=sc.adjacency(),
        g=sc.gain(),
        rating=np.asarray(grid.sources.max_current_a, dtype=float),
        dt=sc.simulation.dt_s,
        equal_tol=sc.consensus.equal_tolerance,
        mode_tol=grid.mode1_tolerance_a,
        i_limit=np.full(len(cap), i_limit),
    )
    bus = Bus(grid.c_bus_f, grid.v_nom_v, sc.voltage_tau_s() or 0.0)  # 0: no voltage regulation
    return profile, ctrl, bus


def _result(
    sc: MicrogridScenario, prof: DayProfiles, totals: dict, **trace: object
) -> MicrogridResult:
    """The run's result: its trace, its totals, and what its metrics and plots need of the
    scenario (capacities, nominal voltage, source names, consensus tolerance)."""
    return MicrogridResult(
        **trace,
        capacity_ah=np.asarray(sc.grid.batteries.capacity_ah, dtype=float),
        v_nom_v=sc.grid.v_nom_v,
        res_names=tuple(prof.res_names),
        consensus_tolerance=sc.consensus.consensus_tolerance,
        **{f"totals_{key}": value for key, value in totals.items()},
    )


def _run_ideal(
    sc: MicrogridScenario, prof: DayProfiles, progress: Callable[[float, float], None] | None
) -> MicrogridResult:
    """Ideal converters: the whole day in one call of the compiled loop."""
    sim, grid = sc.simulation, sc.grid
    profile, ctrl, bus = _loop_inputs(sc, prof, grid.batteries.max_current_a or np.inf)
    n, m = len(ctrl.capacity_ah), len(ctrl.rating)
    steps = sc.steps()
    sensor_noise, sensors = _sensors(sc, m + n, voltage_readings=2)
    if sensor_noise is not None:
        sensors = sensors._replace(noise=sensor_noise.block(steps, voltage_readings=2))
    soc0 = np.asarray(grid.batteries.soc0, dtype=float)
    tr = simulate_ideal(profile, ctrl, bus, sensors, soc0, steps, sc.signalling_window_s())
    dt = sim.dt_s
    circ = _circulating_steps(tr.i_batt)
    error = np.abs(tr.load_estimate - tr.load)
    totals = {
        "duration_s": steps * dt,
        "circulating_events": circ,
        "circulating_events_reference": circ,
        "max_residual_a": float(np.abs(tr.residual).max()),
        "max_dev_v": float(np.abs(tr.v_bus - grid.v_nom_v).max()),
        "shed_ah": float(tr.shed.sum() * dt / 3600),
        "curtailed_ah": float((tr.available.sum(axis=1) - tr.i_res.sum(axis=1)).sum() * dt / 3600),
        "charge_ah": tr.i_batt.sum(axis=0) * dt / 3600,
        "mode_time_s": np.bincount(tr.mode, minlength=5).astype(float) * dt,
        "load_estimate_error_a": np.array(
            [np.percentile(error, 50), np.percentile(error, 95), error.max()]
        ),
    }
    if progress is not None:
        progress(sim.duration_s, sim.duration_s)
    return _result(
        sc, prof, totals, time=tr.time[:-1], soc=tr.soc[:-1], v_bus=tr.v_bus[:-1],
        i_batt=tr.i_batt, i_ref=tr.i_batt, i_res=tr.i_res, available=tr.available,
        load=tr.load, shed=tr.shed, mode=tr.mode, soc_final=tr.soc[-1], dt_s=dt, plant="ideal",
    )  # fmt: skip


def _run_converter(
    sc: MicrogridScenario, prof: DayProfiles, progress: Callable[[float, float], None] | None
) -> MicrogridResult:
    """Converter plant: the compiled loop in chunks (for the progress bar), records joined."""
    sim, grid = sc.simulation, sc.grid
    params, gains, _ = converter_setup(sc)
    a_d, b_d, c_d, d_d = discrete_converter_ss(params, sim.dt_s)
    if np.any(d_d):  # (8.15) is strictly proper; the loop below reads i = C x
        raise ValueError("converter model with a direct feed-through term is not supported")
    reach = dc_gain_a(params) * min(params.duty_zero, 1.0 - params.duty_zero) * _RANGE_MARGIN
    profile, ctrl, bus = _loop_inputs(sc, prof, min(reach, grid.batteries.max_current_a or np.inf))
    loop = CurrentLoop(
        a_d, b_d, c_d, params.duty_zero, gains.kp, gains.ki, gains.u_min, gains.u_max,
        sc.converter.sign_interlock, CIRCULATION_EPS_A,
    )  # fmt: skip
    n, m, nx = len(ctrl.capacity_ah), len(ctrl.rating), a_d.shape[0]
    sensor_noise, sensors = _sensors(sc, m + n, voltage_readings=1)
    src0 = float(profile.res[0].sum())
    if sensors.on:  # the first reading: sources at their initial current, batteries at 0
        first = np.concatenate([profile.res[0], np.zeros(n)]) + sensors.offsets[1:]
        src0 = float(quantise(first, sensors.i_lo, sensors.i_lsb, sensors.top).sum())
    state = ConverterState(
        soc=np.asarray(grid.batteries.soc0, dtype=float).copy(),
        x=np.zeros((n, nx)),
        integ=np.full(n, params.duty_zero),  # integrator at d0: the converters start at 0 A
        ref_prev=np.zeros(n),
        v=grid.v_nom_v,
        v_seen_prev=grid.v_nom_v,
        src_seen_prev=src0,
    )
    hist = np.zeros(ERROR_HISTOGRAM[1] * ERROR_HISTOGRAM[2] + 2, dtype=np.int64)
    steps = sc.steps()
    chunk = max(1, min(int(round(_CHUNK_S / sim.dt_s)), _CHUNK_SAMPLES))
    records, totals = [], []
    for k0 in range(0, steps, chunk):
        k1 = min(k0 + chunk, steps)
        if sensor_noise is not None:
            sensors = sensors._replace(noise=sensor_noise.block(k1 - k0))
        rec, state, tot = simulate_converter(
            profile, ctrl, bus, loop, sensors, state, hist, k0, k1, sim.record_every
        )
        records.append(rec)
        totals.append(tot)
        if progress is not None:
            progress(k1 * sim.dt_s, sim.duration_s)
    rec = ConverterRecords(*(np.concatenate(column) for column in zip(*records, strict=True)))
    error_max = max(t.error_max_a for t in totals)
    summed = {
        "duration_s": steps * sim.dt_s,
        "circulating_events": sum(t.circulating for t in totals),
        "circulating_events_reference": sum(t.circulating_reference for t in totals),
        "max_residual_a": max(t.max_residual_a for t in totals),
        "max_dev_v": max(t.max_dev_v for t in totals),
        "shed_ah": sum(t.shed_ah for t in totals),
        "curtailed_ah": sum(t.curtailed_ah for t in totals),
        "charge_ah": np.sum([t.charge_ah for t in totals], axis=0),
        "mode_time_s": np.sum([t.mode_time_s for t in totals], axis=0),
        "load_estimate_error_a": np.array(
            [
                histogram_percentile(hist, 50.0, error_max),
                histogram_percentile(hist, 95.0, error_max),
                error_max,
            ]
        ),
    }
    return _result(
        sc, prof, summed, time=rec.time, soc=rec.soc, v_bus=rec.v_bus, i_batt=rec.i_batt,
        i_ref=rec.i_ref, i_res=rec.i_res, available=rec.available, load=rec.load,
        shed=rec.shed, mode=rec.mode, soc_final=state.soc.copy(),
        dt_s=sim.dt_s * sim.record_every, plant="converter", converter=to_record(params),
        pi_gains=to_record(gains),
    )  # fmt: skip
