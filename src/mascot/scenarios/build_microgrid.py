"""Wire a microgrid scenario: profiles, graph, sensors, converter loop; run it into a
MicrogridResult."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from mascot.controllers.pi import PIGains, check_pi_stability
from mascot.environment.profiles import (
    DayProfiles,
    load_profile_csv,
    real_day,
    surplus_day,
    synthetic_day,
)
from mascot.errors import ConfigError
from mascot.models.converter import (
    FAST_FILTER,
    SLOW_FILTER,
    dc_gain_a,
    discrete_converter_ss,
)
from mascot.models.sensors import SensorNoise, quantise
from mascot.scenarios.microgrid_schema import MicrogridScenario
from mascot.simulation.microgrid import (
    CIRCULATION_EPS_A,
    ERROR_HISTOGRAM,
    simulate_converter,
    simulate_ideal,
)
from mascot.simulation.microgrid_results import MicrogridResult

__all__ = [
    "build_profiles",
    "check_microgrid",
    "converter_setup",
    "histogram_percentile",
    "run_microgrid",
]

# Chunk of a converter-level run between two progress updates, s of simulated time.
_CHUNK_S = 600.0
# Battery references are kept this far inside the converter's reachable current range, so the
# PI loop is not asked for a current it can only reach in saturation.
_RANGE_MARGIN = 0.95


def _csv_profiles(sc: MicrogridScenario) -> DayProfiles:
    src, path = sc.grid.sources, sc.profiles.file
    if not path:
        raise ConfigError("profiles.file: a CSV path is required when profiles.source = 'file'")
    if not Path(path).is_file():
        raise ConfigError(f"profiles.file: profile CSV {path!r} not found")
    try:
        return load_profile_csv(
            Path(path), res_max_a=dict(zip(src.names, src.max_current_a, strict=True))
        )
    except ConfigError as err:  # about the file's content: name the key, then the file
        detail = str(err).removeprefix(f"{Path(path).name}: ").removeprefix("profiles.")
        raise ConfigError(f"profiles.file: {path}: {detail}") from None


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


def check_microgrid(sc: MicrogridScenario) -> None:
    """Every check beyond the schema: the profiles load, are valid and cover the duration,
    the current loop is stable (converter plant)."""
    _checked_profiles(sc)
    if sc.simulation.plant == "converter":
        converter_setup(sc)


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


def _sensors(sc: MicrogridScenario, n_currents: int) -> tuple[SensorNoise | None, tuple]:
    """The seeded sensor draws (None when off) and the quantiser arguments of the loops."""
    if not sc.sensors.enabled:
        return None, (False, np.zeros(1 + n_currents), 0.0, 1.0, 0.0, 1.0, 1)
    params = sc.sensors.params()
    noise = SensorNoise(params, n_currents, sc.seed)
    return noise, (True, noise.offsets, *params.quantiser())


def run_microgrid(
    sc: MicrogridScenario, progress: Callable[[float, float], None] | None = None
) -> MicrogridResult:
    """Simulate the scenario with the plant it names (ideal converters or converter + PI)."""
    prof = _checked_profiles(sc)
    sim, grid, cons = sc.simulation, sc.grid, sc.consensus
    knots = np.asarray(prof.knots_s, dtype=float)
    load_k = np.ascontiguousarray(np.asarray(prof.demand_knots_a, dtype=float)[:, None])
    res_k = np.ascontiguousarray(np.asarray(prof.res_knots_a, dtype=float))
    rating = np.asarray(grid.sources.max_current_a, dtype=float)
    cap = np.asarray(grid.batteries.capacity_ah, dtype=float)
    soc0 = np.asarray(grid.batteries.soc0, dtype=float)
    adjacency = sc.adjacency()
    steps = sc.steps()
    v_tau = sc.voltage_tau_s() or 0.0  # 0: no voltage regulation
    user_limit = grid.batteries.max_current_a or np.inf
    if sim.plant == "converter":
        return _run_converter(sc, prof, knots, load_k, res_k, rating, cap, soc0, adjacency,
                              steps, v_tau, user_limit, progress)  # fmt: skip
    i_limit = np.full(len(cap), user_limit)
    sensor_noise, sensor_args = _sensors(sc, len(rating) + len(cap))
    noise = (
        np.zeros((0, 2 + len(rating) + len(cap)))
        if sensor_noise is None
        else sensor_noise.block(steps, voltage_readings=2)
    )
    sensors_on, offsets, *quant = sensor_args
    t, soc, v, ib, ir, load, shed, mode, err, residual, avail, estimate = simulate_ideal(
        knots, load_k, res_k, rating, soc0, cap, adjacency, sc.gain(), sim.dt_s, steps,
        grid.c_bus_f, grid.v_nom_v, sc.signalling_window_s(), cons.equal_tolerance,
        grid.mode1_tolerance_a, v_tau, i_limit, sensors_on, noise, offsets, *quant,
    )  # fmt: skip
    dt = sim.dt_s
    circ = _circulating_steps(ib)
    error = np.abs(estimate - load)
    totals = {
        "duration_s": steps * dt,
        "circulating_events": circ,
        "circulating_events_reference": circ,
        "max_residual_a": float(np.abs(residual).max()),
        "max_dev_v": float(np.abs(v - grid.v_nom_v).max()),
        "shed_ah": float(shed.sum() * dt / 3600),
        "curtailed_ah": float((avail.sum(axis=1) - ir.sum(axis=1)).sum() * dt / 3600),
        "charge_ah": ib.sum(axis=0) * dt / 3600,
        "mode_time_s": np.bincount(mode, minlength=5).astype(float) * dt,
        "load_estimate_error_a": np.array(
            [np.percentile(error, 50), np.percentile(error, 95), error.max()]
        ),
    }
    if progress is not None:
        progress(sim.duration_s, sim.duration_s)
    return MicrogridResult(
        time=t[:-1], soc=soc[:-1], v_bus=v[:-1], i_batt=ib, i_ref=ib, i_res=ir, available=avail,
        load=load, shed=shed, mode=mode, capacity_ah=cap, soc_final=soc[-1], dt_s=dt,
        plant="ideal", v_nom_v=grid.v_nom_v, res_names=tuple(prof.res_names), totals=totals,
    )  # fmt: skip


def _run_converter(sc, prof, knots, load_k, res_k, rating, cap, soc0, adjacency, steps, v_tau,
                   user_limit, progress) -> MicrogridResult:  # fmt: skip
    """Converter plant: the compiled loop in chunks (for the progress bar), records joined."""
    sim, grid, cons = sc.simulation, sc.grid, sc.consensus
    params, gains, _ = converter_setup(sc)
    a_d, b_d, c_d, d_d = discrete_converter_ss(params, sim.dt_s)
    if np.any(d_d):  # (8.15) is strictly proper; the loop below reads i = C x
        raise ValueError("converter model with a direct feed-through term is not supported")
    reach = dc_gain_a(params) * min(params.duty_zero, 1.0 - params.duty_zero) * _RANGE_MARGIN
    i_limit = np.full(len(cap), min(reach, user_limit))
    n, m, nx = len(cap), len(rating), a_d.shape[0]
    soc, x = soc0.copy(), np.zeros((n, nx))
    integ = np.full(n, params.duty_zero)  # integrator at d0: the converters start at zero current
    ref_prev = np.zeros(n)
    sensor_noise, sensor_args = _sensors(sc, m + n)
    sensors_on, offsets, *quant = sensor_args
    src0 = float(res_k[0].sum())
    if sensors_on:  # the first reading: sources at their initial current, batteries at 0
        lo, lsb, top = quant[2], quant[3], quant[4]
        first = np.concatenate([res_k[0], np.zeros(n)]) + offsets[1:]
        src0 = float(quantise(first, lo, lsb, top).sum())
    state = (grid.v_nom_v, grid.v_nom_v, src0)
    hist = np.zeros(ERROR_HISTOGRAM[1] * ERROR_HISTOGRAM[2] + 2, dtype=np.int64)
    no_noise = np.zeros((0, 1 + m + n))
    chunk = max(1, int(round(_CHUNK_S / sim.dt_s)))
    records, totals = [], []
    for k0 in range(0, steps, chunk):
        k1 = min(k0 + chunk, steps)
        noise = no_noise if sensor_noise is None else sensor_noise.block(k1 - k0)
        rec, state, tot = simulate_converter(
            knots, load_k, res_k, rating, cap, adjacency, sc.gain(), sim.dt_s, k0, k1,
            grid.c_bus_f, grid.v_nom_v, cons.equal_tolerance, grid.mode1_tolerance_a, v_tau,
            i_limit, a_d, b_d, c_d, params.duty_zero, gains.kp, gains.ki, gains.u_min,
            gains.u_max, sim.record_every, sc.converter.sign_interlock, CIRCULATION_EPS_A,
            sensors_on, noise, offsets, *quant, hist, soc, x, integ, ref_prev, *state,
        )  # fmt: skip
        records.append(rec)
        totals.append(tot)
        if progress is not None:
            progress(k1 * sim.dt_s, sim.duration_s)
    cols = [np.concatenate([r[i] for r in records]) for i in range(10)]
    r_time, r_soc, r_v, r_ref, r_batt, r_res, r_avail, r_load, r_shed, r_mode = cols
    error_max = max(t[8] for t in totals)
    summed = {
        "duration_s": steps * sim.dt_s,
        "circulating_events": sum(t[0] for t in totals),
        "circulating_events_reference": sum(t[1] for t in totals),
        "max_residual_a": max(t[2] for t in totals),
        "max_dev_v": max(t[3] for t in totals),
        "shed_ah": sum(t[4] for t in totals),
        "curtailed_ah": sum(t[5] for t in totals),
        "charge_ah": np.sum([t[6] for t in totals], axis=0),
        "mode_time_s": np.sum([t[7] for t in totals], axis=0),
        "load_estimate_error_a": np.array(
            [
                histogram_percentile(hist, 50.0, error_max),
                histogram_percentile(hist, 95.0, error_max),
                error_max,
            ]
        ),
    }
    return MicrogridResult(
        time=r_time, soc=r_soc, v_bus=r_v, i_batt=r_batt, i_ref=r_ref, i_res=r_res,
        available=r_avail, load=r_load, shed=r_shed, mode=r_mode, capacity_ah=cap,
        soc_final=soc.copy(), dt_s=sim.dt_s * sim.record_every, plant="converter",
        v_nom_v=grid.v_nom_v, res_names=tuple(prof.res_names), totals=summed,
    )  # fmt: skip
