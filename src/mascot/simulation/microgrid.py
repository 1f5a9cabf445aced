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
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mascot.controllers.consensus import dispatch
from mascot.controllers.pi import pi_step_scalar
from mascot.models.battery import soc_step
from mascot.models.sensors import sensor_read

__all__ = ["ERROR_HISTOGRAM", "simulate_converter", "simulate_ideal"]

# A battery current below this magnitude counts as zero when looking for circulating
# currents (one battery charging while another discharges): 1 mA, a current sensor's floor.
CIRCULATION_EPS_A = 1e-3

# Histogram of |load estimate - load| in the converter loop (too many samples to keep): bin 0
# holds errors below LO A, bins 1.. are PER_DECADE per decade (2.3 % wide) up to
# LO 10^DECADES A, the last bin holds anything above. (LO A, bins per decade, decades)
ERROR_HISTOGRAM = (1e-9, 100, 11)
_HIST_LO, _HIST_PER_DECADE, _HIST_DECADES = ERROR_HISTOGRAM
_HIST_LAST = _HIST_PER_DECADE * _HIST_DECADES + 1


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
    knots_s, load_knots, res_knots, rating, soc0, capacity_ah, adjacency, g,
    dt, steps, c_bus, v_nom, window, equal_tol, mode_tol, v_tau, i_limit,
    sensors_on, noise, offsets, v_lo, v_lsb, i_lo, i_lsb, top,
):  # fmt: skip
    """Day loop with ideal converters. Knots: load (K, 1) A, RES available (K, M) A.

    Returns time (T+1,), soc (T+1, N), v_bus (T+1,), i_batt (T, N), i_res (T, M),
    load (T,), shed (T,), mode (T,), i_error (T,), residual (T,) (sources + batteries +
    shed - load during the step, A: the bus balance), available (T, M), load_estimate (T,)
    (the signalling estimate of the step's load, A). v_tau <= 0 disables voltage regulation.

    Sensors (`sensors_on`): each step reads the bus at its start and at the end of the
    window (noise columns 0, 1) and every source and battery current during the window
    (columns 2.., sources then batteries); `noise` (T, 2 + M + N) and `offsets` (1 + M + N)
    as drawn by `mascot.models.sensors.SensorNoise`, quantiser (v_lo, v_lsb, i_lo, i_lsb,
    top). Without sensors `noise` may be empty and the readings are the true values.
    """
    n, m = soc0.shape[0], rating.shape[0]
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
        if sensors_on:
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
        ib, ir, sh, md, err = dispatch(
            soc[k],
            capacity_ah,
            adjacency,
            g,
            d_est,
            avail,
            rating,
            dt,
            equal_tol,
            mode_tol,
            i_limit,
        )
        served = d - sh
        net = ir.sum() + ib.sum() - served
        v_bus[k + 1] = v_win + (dt - window) * net / c_bus
        soc[k + 1] = soc_step(soc[k], ib, dt, capacity_ah)
        i_batt[k], i_res[k], load[k], shed[k] = ib, ir, d, sh
        mode[k], i_error[k], residual[k], available[k] = md, err, net, avail
        batt_prev, res_prev = ib, ir
    return (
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
    knots_s, load_knots, res_knots, rating, capacity_ah, adjacency, g,
    ts, k_start, k_stop, c_bus, v_nom, equal_tol, mode_tol, v_tau, i_limit,
    a_d, b_d, c_d, duty_zero, kp, ki, u_min, u_max, record_every, interlock, interlock_a,
    sensors_on, noise, offsets, v_lo, v_lsb, i_lo, i_lsb, top, error_hist,
    soc, x, integ, ref_prev, v, v_seen_prev, src_seen_prev,
):  # fmt: skip
    """Converter-level loop at Ts over samples k_start..k_stop-1 (chunks of one run chain).

    Per battery x(k+1) = A x + B (d - d0), i = C x, with d from the PI step of
    `mascot.controllers.pi` (saturated, conditional integration) on the current error, every
    sample. State in and out: soc (N,), x (N, nx), integ (N,) and ref_prev (N,), the
    references applied at the previous sample (all modified in place), and (v, v_seen_prev,
    src_seen_prev): the bus voltage now, the controller's reading of it one sample ago, and its
    reading of the sum of the source and battery currents of the previous sample.

    Sensors (`sensors_on`): each sample reads the bus (noise column 0) and, after the
    dispatch, every source and battery current (columns 1.., sources then batteries) for the
    next sample's estimate; `noise` (k_stop - k_start, 1 + M + N) and `offsets` (1 + M + N)
    from `mascot.models.sensors.SensorNoise`. |estimate - load| of every sample is counted
    in `error_hist` (`ERROR_HISTOGRAM` layout, modified in place).

    Returns the samples recorded every `record_every` (time, soc, v_bus, i_ref, i_batt, i_res,
    available, load, shed, mode), the state (v, v_seen_prev, src_seen_prev), and totals over
    every sample: circulating events (actual currents), circulating events (references), max
    |bus residual| A, max |V - V_nom| V, shed Ah, curtailed Ah, charge Ah per battery, mode
    time s, max |load estimate - load| A.
    """
    n, m, nx = soc.shape[0], rating.shape[0], a_d.shape[0]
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
        v_seen = sensor_read(v, offsets[0] + noise[row, 0], v_lo, v_lsb, top) if sensors_on else v
        # DC-bus signalling over the previous sample (at k = 0 the bus has not moved yet).
        d_est = src_seen_prev - c_bus * (v_seen - v_seen_prev) / ts if k > 0 else src_seen_prev
        error = abs(d_est - d)
        error_max = max(error_max, error)
        error_hist[_histogram_bin(error)] += 1
        if v_tau > 0.0:
            d_est += c_bus * (v_nom - v_seen) / v_tau
        i_ref, ir, sh, md, err = dispatch(
            soc, capacity_ah, adjacency, g, d_est, avail, rating, ts, equal_tol, mode_tol, i_limit
        )
        if interlock:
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
                if current[i] * err < 0.0 and abs(current[i]) > interlock_a:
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
                if ahead * err < 0.0 and abs(ahead) > interlock_a:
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
        if sensors_on:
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
    records = (r_time, r_soc, r_v, r_ref, r_batt, r_res, r_avail, r_load, r_shed, r_mode)
    totals = (
        circ, circ_ref, max_residual, max_dev, shed_ah, curtailed_ah, charge_ah, mode_time,
        error_max,
    )  # fmt: skip
    return records, (v, v_seen_prev, src_seen_prev), totals
