"""Closed loops of the islanded DC microgrid (thesis ch. 8), compiled with numba.

Two plants share the controller of `mascot.controllers.consensus`:

- `simulate_ideal`: the converters reach their set points at once (Examples 1 and 2, dT = 1 s).
  Each step starts with a short signalling window during which the currents are still those
  of the previous step while the load has changed; the controller reads the bus voltage
  change over that window (DC-bus signalling, Sec. 8.1.3), estimates the load, dispatches,
  and the new currents hold for the rest of the step. With a 20 mF bus a whole second of
  mismatch would move the bus by tens of volts, so the window (1 ms by default) is where the
  estimate comes from, as the converters' fast loops do in a real grid.
- `simulate_converter`: every battery's current comes out of its converter (8.15) driven by a
  discrete PI loop (Example 3, Ts = 1 ms, also run for a whole day). The controller estimates
  the load from the bus voltage change over the previous sample.

Profiles are given as knots (times, load, available RES currents) and interpolated linearly
inside the loop, so a 1 ms day needs no 86.4 M-sample arrays; the converter loop records every
`record_every` samples and keeps the metrics that need every sample (circulating-current
events, bus balance, extreme voltages, energies) as running sums.

Optional voltage regulation (the thesis' future work): the controller adds
C_bus (V_nom - V) / tau to its load estimate, so the bus deviation decays with time constant
tau; the extra current is dispatched by the same rules, so the consensus and the
no-circulating-current property are kept.

Optional sensors (`mascot.models.sensors`): with `sensors_on` the controller reads the bus
voltage and every source and battery current through a quantised, noisy, offset sensor
(noise pre-drawn by the caller, channel order [voltage reading(s), sources, batteries]);
the estimate made from those readings is what is dispatched, so its error flows into the
bus balance, which is integrated from the true currents. The converters' inner current loops
(PI and sign interlock) use the converter's own current, modelled exact. Both loops return
the signalling estimate (before the voltage-regulation term) for `load_estimate_error_a`.

The loops take and return named tuples of arrays and scalars (numba compiles them like plain
arguments): `ProfileKnots`, `DispatchParams` (`mascot.controllers.consensus`), `Bus`,
`Sensors`, `CurrentLoop` and `ConverterState` in; `IdealTrace`, `ConverterRecords` and
`ConverterTotals` out. Build them with float64 arrays and Python floats: numba compiles one
version per combination of field types.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from mascot.controllers.consensus import DispatchParams, dispatch
from mascot.controllers.pi import pi_step_scalar
from mascot.models.battery import soc_step
from mascot.models.sensors import sensor_read

__all__ = [
    "ERROR_HISTOGRAM",
    "Bus",
    "ConverterRecords",
    "ConverterState",
    "ConverterTotals",
    "CurrentLoop",
    "IdealTrace",
    "ProfileKnots",
    "Sensors",
    "simulate_converter",
    "simulate_ideal",
]

# A battery current below this magnitude counts as zero when looking for circulating
# currents (one battery charging while another discharges): 1 mA, a current sensor's floor.
CIRCULATION_EPS_A = 1e-3

# Histogram of |load estimate - load| in the converter loop (too many samples to keep): bin 0
# holds errors below LO A, bins 1.. are PER_DECADE per decade (2.3 % wide) up to
# LO 10^DECADES A, the last bin holds anything above. (LO A, bins per decade, decades)
ERROR_HISTOGRAM = (1e-9, 100, 11)
_HIST_LO, _HIST_PER_DECADE, _HIST_DECADES = ERROR_HISTOGRAM
_HIST_LAST = _HIST_PER_DECADE * _HIST_DECADES + 1


class ProfileKnots(NamedTuple):
    """The day as knots of piecewise-linear profiles, interpolated inside the loops.

    time_s (K,) s, increasing; load (K, 1) A demanded; res (K, M) A available from each RES
    unit under MPPT.
    """

    time_s: np.ndarray
    load: np.ndarray
    res: np.ndarray


class Bus(NamedTuple):
    """The common DC bus: capacitance c_bus F, nominal voltage v_nom V, and the time constant
    v_tau s of the optional voltage regulation (<= 0: off)."""

    c_bus: float
    v_nom: float
    v_tau: float


class Sensors(NamedTuple):
    """What the controller reads through (`mascot.models.sensors`).

    on: read through the sensors (False: exact readings, `noise` may be empty); noise: the
    pre-drawn noise of the loop's readings, one row per step or sample (column layout in each
    loop's docstring); offsets (1 + M + N,): bus voltage, sources, batteries; the quantiser
    (`SensorParams.quantiser`): voltage lo V and LSB V, current lo A and LSB A, top code.
    """

    on: bool
    noise: np.ndarray
    offsets: np.ndarray
    v_lo: float
    v_lsb: float
    i_lo: float
    i_lsb: float
    top: int


class CurrentLoop(NamedTuple):
    """Each battery's converter (8.15) and its PI current loop (`mascot.controllers.pi`).

    a_d (nx, nx), b_d (nx, 1), c_d (1, nx): the ZOH model `discrete_converter_ss` at the
    loop's sampling time (input d - duty_zero); kp, ki, u_min, u_max: the PI (`PIGains`);
    interlock: hold the references while the batteries' currents reverse; interlock_a A: a
    current below this counts as zero for the interlock.
    """

    a_d: np.ndarray
    b_d: np.ndarray
    c_d: np.ndarray
    duty_zero: float
    kp: float
    ki: float
    u_min: float
    u_max: float
    interlock: bool
    interlock_a: float


class ConverterState(NamedTuple):
    """State of a converter-level run between two chunks.

    soc (N,), x (N, nx) converter states, integ (N,) PI integrators, ref_prev (N,) A the
    references of the previous sample (the arrays are updated in place); v V the bus voltage
    now, v_seen_prev V the controller's reading of it one sample ago, src_seen_prev A its
    reading of the sum of the source and battery currents of the previous sample.
    """

    soc: np.ndarray
    x: np.ndarray
    integ: np.ndarray
    ref_prev: np.ndarray
    v: float
    v_seen_prev: float
    src_seen_prev: float


class IdealTrace(NamedTuple):
    """What `simulate_ideal` returns over T steps of dT.

    time (T+1,) s, soc (T+1, N), v_bus (T+1,) V at the step boundaries; per step: i_batt (T, N)
    A, i_res (T, M) A, load (T,) A, shed (T,) A, mode (T,), i_error (T,) A, residual (T,) A
    (sources + batteries + shed - load during the step: the bus balance), available (T, M) A,
    load_estimate (T,) A (the signalling estimate of the step's load).
    """

    time: np.ndarray
    soc: np.ndarray
    v_bus: np.ndarray
    i_batt: np.ndarray
    i_res: np.ndarray
    load: np.ndarray
    shed: np.ndarray
    mode: np.ndarray
    i_error: np.ndarray
    residual: np.ndarray
    available: np.ndarray
    load_estimate: np.ndarray


class ConverterRecords(NamedTuple):
    """The samples `simulate_converter` records (every `record_every`-th): time s, soc,
    v_bus V, i_ref A, i_batt A, i_res A, available A, load A, shed A, mode."""

    time: np.ndarray
    soc: np.ndarray
    v_bus: np.ndarray
    i_ref: np.ndarray
    i_batt: np.ndarray
    i_res: np.ndarray
    available: np.ndarray
    load: np.ndarray
    shed: np.ndarray
    mode: np.ndarray


class ConverterTotals(NamedTuple):
    """Totals of `simulate_converter` over every sample of a chunk: circulating-current
    samples (actual currents, references), max |bus residual| A, max |V - V_nom| V, shed Ah,
    curtailed Ah, charge (N,) Ah per battery, time (5,) s in each mode (index = mode), max
    |load estimate - load| A."""

    circulating: int
    circulating_reference: int
    max_residual_a: float
    max_dev_v: float
    shed_ah: float
    curtailed_ah: float
    charge_ah: np.ndarray
    mode_time_s: np.ndarray
    error_max_a: float


@njit(cache=True)
def _interp(t: float, knots: np.ndarray, values: np.ndarray, start: int) -> tuple:
    """Linear interpolation at t of rows `values[k]` given at increasing `knots`; `start` is
    a hint (times only increase in a simulation). Returns (value row, new hint)."""
    k = start
    last = knots.shape[0] - 1
    while k < last - 1 and knots[k + 1] <= t:
        k += 1
    if t <= knots[0]:
        return values[0].copy(), 0
    if t >= knots[last]:
        return values[last].copy(), k
    w = (t - knots[k]) / (knots[k + 1] - knots[k])
    return (1.0 - w) * values[k] + w * values[k + 1], k


@njit(cache=True)
def _circulating(i_batt: np.ndarray) -> bool:
    return i_batt.max() > CIRCULATION_EPS_A and i_batt.min() < -CIRCULATION_EPS_A


@njit(cache=True)
def simulate_ideal(
    profile: ProfileKnots,
    ctrl: DispatchParams,
    bus: Bus,
    sensors: Sensors,
    soc0: np.ndarray,
    steps: int,
    window: float,
) -> IdealTrace:
    """Day loop with ideal converters: `steps` steps of dT = `ctrl.dt` s from the SoCs `soc0`
    (N,), each opened by a signalling window of `window` s.

    Sensors (`sensors.on`): each step reads the bus at its start and at the end of the
    window (noise columns 0, 1) and every source and battery current during the window
    (columns 2.., sources then batteries); `sensors.noise` (T, 2 + M + N) as drawn by
    `mascot.models.sensors.SensorNoise`. Without sensors the readings are the true values.
    """
    knots_s, load_knots, res_knots = profile
    dt, capacity_ah = ctrl.dt, ctrl.capacity_ah
    c_bus, v_nom, v_tau = bus
    _, noise, offsets, v_lo, v_lsb, i_lo, i_lsb, top = sensors
    n, m = soc0.shape[0], ctrl.rating.shape[0]
    time = np.arange(steps + 1) * dt
    soc = np.zeros((steps + 1, n))
    v_bus = np.zeros(steps + 1)
    i_batt = np.zeros((steps, n))
    i_res = np.zeros((steps, m))
    load = np.zeros(steps)
    shed = np.zeros(steps)
    mode = np.zeros(steps, dtype=np.int64)
    i_error = np.zeros(steps)
    residual = np.zeros(steps)
    available = np.zeros((steps, m))
    load_estimate = np.zeros(steps)
    soc[0] = soc0
    v_bus[0] = v_nom
    batt_prev = np.zeros(n)
    res_prev, _ = _interp(0.0, knots_s, res_knots, 0)
    hint = 0
    for k in range(steps):
        t = k * dt
        d_row, hint_d = _interp(t, knots_s, load_knots, hint)
        avail, _ = _interp(t, knots_s, res_knots, hint)
        hint = hint_d
        d = d_row[0]
        # Signalling window: previous currents, new load.
        i_old = batt_prev.sum() + res_prev.sum()
        v_win = v_bus[k] + window * (i_old - d) / c_bus
        if sensors.on:
            v_start = sensor_read(v_bus[k], offsets[0] + noise[k, 0], v_lo, v_lsb, top)
            v_seen = sensor_read(v_win, offsets[0] + noise[k, 1], v_lo, v_lsb, top)
            i_seen = 0.0
            for j in range(m):
                i_seen += sensor_read(
                    res_prev[j], offsets[1 + j] + noise[k, 2 + j], i_lo, i_lsb, top
                )
            for j in range(n):
                e = offsets[1 + m + j] + noise[k, 2 + m + j]
                i_seen += sensor_read(batt_prev[j], e, i_lo, i_lsb, top)
        else:
            v_start, v_seen, i_seen = v_bus[k], v_win, i_old
        d_est = i_seen - c_bus * (v_seen - v_start) / window
        load_estimate[k] = d_est
        if v_tau > 0.0:
            d_est += c_bus * (v_nom - v_seen) / v_tau
        ib, ir, sh, md, err = dispatch(soc[k], d_est, avail, ctrl)
        served = d - sh
        net = ir.sum() + ib.sum() - served
        v_bus[k + 1] = v_win + (dt - window) * net / c_bus
        soc[k + 1] = soc_step(soc[k], ib, dt, capacity_ah)
        i_batt[k], i_res[k], load[k], shed[k] = ib, ir, d, sh
        mode[k], i_error[k], residual[k], available[k] = md, err, net, avail
        batt_prev, res_prev = ib, ir
    return IdealTrace(
        time, soc, v_bus, i_batt, i_res, load, shed, mode, i_error, residual, available,
        load_estimate,
    )  # fmt: skip


@njit(cache=True)
def _histogram_bin(error: float) -> int:
    """Bin of |load estimate - load| A in the `ERROR_HISTOGRAM` layout."""
    if error < _HIST_LO:
        return 0
    b = 1 + int(math.log10(error / _HIST_LO) * _HIST_PER_DECADE)
    return min(b, _HIST_LAST)


_pi_step = njit(cache=True)(pi_step_scalar)


@njit(cache=True)
def simulate_converter(
    profile: ProfileKnots,
    ctrl: DispatchParams,
    bus: Bus,
    loop: CurrentLoop,
    sensors: Sensors,
    state: ConverterState,
    error_hist: np.ndarray,
    k_start: int,
    k_stop: int,
    record_every: int,
) -> tuple[ConverterRecords, ConverterState, ConverterTotals]:
    """Converter-level loop at Ts = `ctrl.dt` over samples k_start..k_stop-1 (chunks of one
    run chain).

    Per battery x(k+1) = A x + B (d - d0), i = C x, with d from the PI step of
    `mascot.controllers.pi` (saturated, conditional integration) on the current error, every
    sample. The arrays of `state` are modified in place; the returned state holds them and the
    new scalars.

    Sensors (`sensors.on`): each sample reads the bus (noise column 0) and, after the
    dispatch, every source and battery current (columns 1.., sources then batteries) for the
    next sample's estimate; `sensors.noise` (k_stop - k_start, 1 + M + N) from
    `mascot.models.sensors.SensorNoise`. |estimate - load| of every sample is counted in
    `error_hist` (`ERROR_HISTOGRAM` layout, modified in place).

    Returns the samples recorded every `record_every`, the state, and the totals over every
    sample of the chunk.
    """
    knots_s, load_knots, res_knots = profile
    ts, capacity_ah = ctrl.dt, ctrl.capacity_ah
    c_bus, v_nom, v_tau = bus
    a_d, b_d, c_d, duty_zero = loop.a_d, loop.b_d, loop.c_d, loop.duty_zero
    kp, ki, u_min, u_max = loop.kp, loop.ki, loop.u_min, loop.u_max
    _, noise, offsets, v_lo, v_lsb, i_lo, i_lsb, top = sensors
    soc, x, integ, ref_prev, v, v_seen_prev, src_seen_prev = state
    n, m, nx = soc.shape[0], ctrl.rating.shape[0], a_d.shape[0]
    first = (k_start + record_every - 1) // record_every
    last = (k_stop + record_every - 1) // record_every
    rec = last - first
    r_time = np.zeros(rec)
    r_soc = np.zeros((rec, n))
    r_v = np.zeros(rec)
    r_ref = np.zeros((rec, n))
    r_batt = np.zeros((rec, n))
    r_res = np.zeros((rec, m))
    r_avail = np.zeros((rec, m))
    r_load = np.zeros(rec)
    r_shed = np.zeros(rec)
    r_mode = np.zeros(rec, dtype=np.int64)
    current = np.zeros(n)
    circ, circ_ref, max_residual, max_dev = 0, 0, 0.0, 0.0
    shed_ah, curtailed_ah = 0.0, 0.0
    charge_ah = np.zeros(n)
    mode_time = np.zeros(5)
    error_max = 0.0
    hint, r = 0, 0
    for k in range(k_start, k_stop):
        t = k * ts
        d_row, hint_d = _interp(t, knots_s, load_knots, hint)
        avail, _ = _interp(t, knots_s, res_knots, hint)
        hint = hint_d
        d = d_row[0]
        for i in range(n):  # battery currents now: outputs of the converter states
            acc = 0.0
            for j in range(nx):
                acc += c_d[0, j] * x[i, j]
            current[i] = acc
        row = k - k_start
        v_seen = sensor_read(v, offsets[0] + noise[row, 0], v_lo, v_lsb, top) if sensors.on else v
        # DC-bus signalling over the previous sample (at k = 0 the bus has not moved yet).
        d_est = src_seen_prev - c_bus * (v_seen - v_seen_prev) / ts if k > 0 else src_seen_prev
        error = abs(d_est - d)
        error_max = max(error_max, error)
        error_hist[_histogram_bin(error)] += 1
        if v_tau > 0.0:
            d_est += c_bus * (v_nom - v_seen) / v_tau
        i_ref, ir, sh, md, err = dispatch(soc, d_est, avail, ctrl)
        if loop.interlock:
            # No battery starts to flow one way while another still flows the other way (the
            # converters need a few samples to reverse): when the commanded direction changes
            # (no battery was given a reference the new way at the previous sample), hold the
            # new references at zero until the old currents have died out; the bus capacitor
            # covers the gap. A battery left at a zero reference still counts as flowing the
            # old way if its loop's transient will carry it there at the next sample
            # (one-step prediction of its own PI and converter): the references of two
            # samples ago still ring in it. Once the new direction has started nothing is
            # held: a battery flowing the other way then is the few-percent overshoot of a
            # reference that dropped to zero, and holding every reference would only make
            # the others overshoot too.
            started = False
            for i in range(n):
                if ref_prev[i] * err > 0.0:
                    started = True
            for i in range(n):
                if started:
                    break
                if current[i] * err < 0.0 and abs(current[i]) > loop.interlock_a:
                    i_ref[:] = 0.0
                    break
                if i_ref[i] != 0.0:
                    continue
                duty, _ = _pi_step(integ[i], -current[i], kp, ki, ts, u_min, u_max)
                ahead = 0.0
                for a in range(nx):
                    acc = b_d[a, 0] * (duty - duty_zero)
                    for b in range(nx):
                        acc += a_d[a, b] * x[i, b]
                    ahead += c_d[0, a] * acc
                if ahead * err < 0.0 and abs(ahead) > loop.interlock_a:
                    i_ref[:] = 0.0
                    break
        for i in range(n):  # PI current loops, then the converter states
            duty, integ[i] = _pi_step(integ[i], i_ref[i] - current[i], kp, ki, ts, u_min, u_max)
            xn = np.zeros(nx)
            for a in range(nx):
                acc = b_d[a, 0] * (duty - duty_zero)
                for b in range(nx):
                    acc += a_d[a, b] * x[i, b]
                xn[a] = acc
            x[i] = xn
        ref_prev[:] = i_ref
        served = d - sh
        net = ir.sum() + current.sum() - served
        if k % record_every == 0:
            r_time[r], r_soc[r], r_v[r], r_ref[r], r_batt[r] = t, soc, v, i_ref, current
            r_res[r], r_avail[r], r_load[r], r_shed[r], r_mode[r] = ir, avail, d, sh, md
            r += 1
        v_seen_prev = v_seen
        v = v + ts * net / c_bus
        soc[:] = soc_step(soc, current, ts, capacity_ah)
        if sensors.on:
            src_seen_prev = 0.0
            for j in range(m):
                e = offsets[1 + j] + noise[row, 1 + j]
                src_seen_prev += sensor_read(ir[j], e, i_lo, i_lsb, top)
            for i in range(n):
                e = offsets[1 + m + i] + noise[row, 1 + m + i]
                src_seen_prev += sensor_read(current[i], e, i_lo, i_lsb, top)
        else:
            src_seen_prev = ir.sum() + current.sum()
        circ += _circulating(current)
        circ_ref += _circulating(i_ref)
        max_residual = max(max_residual, abs(net))
        max_dev = max(max_dev, abs(v - v_nom))
        shed_ah += sh * ts / 3600.0
        curtailed_ah += (avail.sum() - ir.sum()) * ts / 3600.0
        charge_ah += current * ts / 3600.0
        mode_time[md] += ts
    records = ConverterRecords(
        r_time, r_soc, r_v, r_ref, r_batt, r_res, r_avail, r_load, r_shed, r_mode
    )
    totals = ConverterTotals(
        circ, circ_ref, max_residual, max_dev, shed_ah, curtailed_ah, charge_ah, mode_time,
        error_max,
    )  # fmt: skip
    return records, ConverterState(soc, x, integ, ref_prev, v, v_seen_prev, src_seen_prev), totals
