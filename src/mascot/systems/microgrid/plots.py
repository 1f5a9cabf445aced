"""Figures of an islanded DC microgrid run (thesis ch. 8, Figs. 8.1.2-8.1.9).

Every function takes a `MicrogridResult` and returns a `matplotlib.figure.Figure` built without
pyplot, so nothing here depends on a display, a backend or global figure state.

Conventions: the time axis is in hours when the run lasts 2 h or more, in seconds otherwise;
battery i (1-based) is labelled with its capacity, "battery 2 (100 Ah)"; a battery current is
positive when the battery discharges (feeds the bus); the operating modes 1-4 of Sec. 8.1.2 are
shaded in the background of the time plots, one light colour per mode.

Long traces: a trace longer than `DECIMATE_ABOVE` samples is drawn as a min/max envelope. It is
cut into `ENVELOPE_BINS` bins of equal length and every bin contributes its minimum and its
maximum sample, in the order they occur and at their own times. A one-sample spike therefore
stays visible (plain striding would drop it at random) and a line has at most
2 * `ENVELOPE_BINS` points, about two bins per pixel of a saved figure. The mode shading and
timeline of a long trace use the majority mode of each bin. Numbers printed on the figures
(fractions of time in each mode) always come from the full trace.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from mascot.plots.files import TAB10, save_figures
from mascot.systems.microgrid.result import MicrogridResult

__all__ = [
    "DECIMATE_ABOVE",
    "ENVELOPE_BINS",
    "MODE_NAMES",
    "battery_labels",
    "decimate_minmax",
    "mode_fractions",
    "mode_intervals",
    "plot_battery_currents",
    "plot_battery_currents_zoom",
    "plot_bus_voltage",
    "plot_currents_day",
    "plot_mode_timeline",
    "plot_res_currents",
    "plot_run_current_loop",
    "plot_soc",
    "save_microgrid_plots",
    "time_unit",
]

DECIMATE_ABOVE = 20_000
ENVELOPE_BINS = 2_000
HOURS_FROM_S = 7_200.0
MODES = (1, 2, 3, 4)
MODE_NAMES = {1: "balanced", 2: "deficit", 3: "charging", 4: "curtailing"}
_MODE_BASE_COLORS = {1: "#7f7f7f", 2: "#d62728", 3: "#2ca02c", 4: "#e6a800"}
_SOURCE_COLORS = ("tab:orange", "tab:cyan", "tab:olive", "tab:pink", "tab:brown", "tab:purple")
LOAD_COLOR = "k"
SUPPLIED_COLOR = "tab:blue"
AVAILABLE_COLOR = "tab:orange"
ERROR_COLOR = "tab:purple"
_DEFAULT_LABELS = ("without", "with")


def _mix_white(color: str, strength: float) -> tuple[float, float, float]:
    """`color` blended with white: strength 1 keeps it, 0 gives white (opaque, no alpha)."""
    rgb = np.asarray(to_rgb(color))
    return tuple(float(c) for c in 1.0 - strength * (1.0 - rgb))


MODE_SHADE_COLORS = {k: _mix_white(c, 0.18) for k, c in _MODE_BASE_COLORS.items()}
MODE_BAR_COLORS = {k: _mix_white(c, 0.75) for k, c in _MODE_BASE_COLORS.items()}


def _mode_label(k: int) -> str:
    return f"mode {k}: {MODE_NAMES[k]}"


def battery_labels(result: MicrogridResult) -> list[str]:
    """Legend label of every battery: "battery i (C Ah)", i from 1."""
    return [f"battery {i + 1} ({float(c):g} Ah)" for i, c in enumerate(result.capacity_ah)]


def _source_labels(result: MicrogridResult) -> list[str]:
    m = result.i_res.shape[1]
    names = list(result.res_names)
    return [names[j] if j < len(names) and names[j] else f"source {j + 1}" for j in range(m)]


def _cycle(palette: tuple[str, ...], n: int) -> list[str]:
    return [palette[i % len(palette)] for i in range(n)]


# --- time axis, decimation and modes ------------------------------------------------------------


def _duration_s(result: MicrogridResult) -> float:
    """Length of the run in s: first to last sample plus one sampling step."""
    t = np.asarray(result.time, dtype=float)
    return float(t[-1] - t[0] + result.dt_s) if len(t) else 0.0


def time_unit(duration_s: float) -> tuple[float, str]:
    """(seconds per unit, unit) of the time axis: hours for runs of 2 h or more, else seconds."""
    return (3600.0, "h") if duration_s >= HOURS_FROM_S else (1.0, "s")


def _bins(n: int) -> np.ndarray:
    """(bins, size) sample indices cutting n samples into ENVELOPE_BINS equal bins; the last
    bin is padded with the last sample."""
    size = -(-n // ENVELOPE_BINS)
    bins = -(-n // size)
    return np.minimum(np.arange(bins * size).reshape(bins, size), n - 1)


def decimate_minmax(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) to draw for a 1-D trace: itself up to DECIMATE_ABOVE samples, else its min/max
    envelope over ENVELOPE_BINS bins (both extremes of every bin, in time order)."""
    t, y = np.asarray(t), np.asarray(y)
    n = len(y)
    if n <= DECIMATE_ABOVE:
        return t, y
    idx = _bins(n)
    block = y[idx]
    rows = np.arange(idx.shape[0])
    lo = idx[rows, np.argmin(block, axis=1)]
    hi = idx[rows, np.argmax(block, axis=1)]
    keep = np.column_stack([np.minimum(lo, hi), np.maximum(lo, hi)]).ravel()
    return t[keep], y[keep]


def _plot(ax: Axes, t: np.ndarray, y: np.ndarray, **kwargs) -> Line2D:
    (line,) = ax.plot(*decimate_minmax(t, y), **kwargs)
    return line


def _edges(result: MicrogridResult, n: int) -> np.ndarray:
    """(n + 1,) s: sample k of a length-n trace holds over [edges[k], edges[k + 1])."""
    t = np.asarray(result.time, dtype=float)
    if len(t) >= n + 1:
        return t[: n + 1]
    return np.concatenate([t[:n], [t[n - 1] + result.dt_s]])


def mode_intervals(result: MicrogridResult) -> dict[int, np.ndarray]:
    """For every mode 1-4, its intervals as (K, 2) rows (start s, width s), as broken_barh
    takes them. A trace longer than DECIMATE_ABOVE samples is first reduced to the majority
    mode of each of ENVELOPE_BINS bins."""
    mode = np.asarray(result.mode, dtype=np.int64)
    edges = _edges(result, len(mode))
    if len(mode) > DECIMATE_ABOVE:
        idx = _bins(len(mode))
        block = mode[idx]
        counts = np.stack([(block == k).sum(axis=1) for k in range(5)], axis=1)
        mode = np.argmax(counts, axis=1)  # 0 (unset) only where a bin has no mode 1-4 sample
        edges = np.concatenate([edges[idx[:, 0]], edges[-1:]])
    change = np.flatnonzero(np.diff(mode)) + 1
    starts = np.concatenate([[0], change])
    stops = np.concatenate([change, [len(mode)]])
    out = {}
    for k in MODES:
        sel = mode[starts] == k
        a, b = edges[starts[sel]], edges[stops[sel]]
        out[k] = np.column_stack([a, b - a])
    return out


def mode_fractions(result: MicrogridResult) -> dict[int, float]:
    """Fraction of the run's time spent in each mode 1-4.

    From `totals_mode_time_s` (indexed by mode, counted over every controller sample) when
    the run recorded it, else from the samples of the trace."""
    mode_time = np.asarray(result.totals_mode_time_s, dtype=float).ravel()
    if mode_time.shape == (5,) and mode_time[1:].sum() > 0.0:
        share = mode_time[1:] / mode_time[1:].sum()
    else:
        mode = np.asarray(result.mode)
        share = np.array([(mode == k).sum() for k in MODES], dtype=float) / max(len(mode), 1)
    return {k: float(s) for k, s in zip(MODES, share, strict=True)}


def _shade_modes(ax: Axes, result: MicrogridResult, scale: float) -> None:
    """Light background band over the full height of `ax` for every interval of every mode."""
    for k, ranges in mode_intervals(result).items():
        if not len(ranges):
            continue
        x0 = ranges[:, 0] / scale
        x1 = (ranges[:, 0] + ranges[:, 1]) / scale
        verts = np.stack(
            [
                np.column_stack([x0, np.zeros_like(x0)]),
                np.column_stack([x0, np.ones_like(x0)]),
                np.column_stack([x1, np.ones_like(x0)]),
                np.column_stack([x1, np.zeros_like(x0)]),
            ],
            axis=1,
        )
        bands = PolyCollection(
            verts,
            facecolors=[MODE_SHADE_COLORS[k]],
            edgecolors="none",
            linewidths=0.0,
            transform=ax.get_xaxis_transform(),
            zorder=0,
        )
        ax.add_collection(bands, autolim=False)


def _mode_handles() -> list[Patch]:
    return [
        Patch(facecolor=MODE_SHADE_COLORS[k], edgecolor="0.55", label=_mode_label(k)) for k in MODES
    ]


def _time_axis(ax: Axes, result: MicrogridResult, scale: float, unit: str) -> None:
    t = np.asarray(result.time, dtype=float)
    ax.set_xlim(t[0] / scale, (t[0] + _duration_s(result)) / scale)
    ax.set_xlabel(f"time [{unit}]")
    if unit == "h":
        ax.xaxis.set_major_locator(MaxNLocator(steps=[1, 2, 3, 6, 10]))


def _legend(fig: Figure, handles: list, title: str | None = None) -> None:
    fig.legend(handles=handles, loc="outside right upper", fontsize=8, title=title)


def _time(result: MicrogridResult, n: int, scale: float) -> np.ndarray:
    return np.asarray(result.time[:n], dtype=float) / scale


# --- figures ------------------------------------------------------------------------------------


def plot_currents_day(result: MicrogridResult) -> Figure:
    """Demand, RES available (MPPT) and supplied, and I_error = load - sum(available), Fig. 8.1.2.

    Top: the load, the sum of the sources' available currents and of their supplied currents
    (the two differ only when the sources curtail, mode 4), and the unserved load if any.
    Bottom: I_error (> 0: deficit). Background: operating mode.
    """
    fig = Figure(figsize=(10.0, 6.5), layout="constrained")
    ax_i, ax_e = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    scale, unit = time_unit(_duration_s(result))
    load = np.asarray(result.load, dtype=float)
    t = _time(result, len(load), scale)
    available = np.asarray(result.available, dtype=float).sum(axis=1)
    supplied = np.asarray(result.i_res, dtype=float).sum(axis=1)
    shed = np.asarray(result.shed, dtype=float)
    for ax in (ax_i, ax_e):
        _shade_modes(ax, result, scale)
        ax.grid(alpha=0.3)
    handles = [
        _plot(ax_i, t, load, color=LOAD_COLOR, linewidth=1.4, label="$I_{demand}$ (load)"),
        _plot(ax_i, t, supplied, color=SUPPLIED_COLOR, linewidth=1.2, label="RES supplied, sum"),
        _plot(
            ax_i,
            t,
            available,
            color=AVAILABLE_COLOR,
            linestyle=":",
            linewidth=1.8,
            label="$I_{RES}$ available (MPPT), sum",
        ),
    ]
    if shed.max(initial=0.0) > 0.0:
        handles.append(_plot(ax_i, t, shed, color="tab:red", linewidth=1.0, label="load shed"))
    handles.append(
        _plot(
            ax_e,
            t,
            load - available,
            color=ERROR_COLOR,
            linewidth=1.2,
            label="$I_{error}$ = load - sum(available)",
        )
    )
    ax_e.axhline(0.0, color="k", linewidth=0.7, zorder=1.5)
    ax_i.set(ylabel="current [A]", title="Demanded and produced currents")
    ax_i.set_ylim(bottom=min(0.0, ax_i.get_ylim()[0]))
    ax_e.set(ylabel="$I_{error}$ [A]  (> 0: deficit)", title="Current mismatch $I_{error}$")
    _time_axis(ax_e, result, scale, unit)
    _legend(fig, handles + _mode_handles())
    return fig


def plot_soc(result: MicrogridResult) -> Figure:
    """State of charge of every battery vs time, y from 0 to 1 (Figs. 8.1.3, 8.1.5, 8.1.9)."""
    fig = Figure(figsize=(10.0, 4.8), layout="constrained")
    ax = fig.add_subplot()
    scale, unit = time_unit(_duration_s(result))
    soc = np.asarray(result.soc, dtype=float)
    t = _time(result, len(soc), scale)
    _shade_modes(ax, result, scale)
    colors = _cycle(TAB10, soc.shape[1])
    handles = [
        _plot(ax, t, soc[:, i], color=colors[i], linewidth=1.4, label=label, clip_on=False)
        for i, label in enumerate(battery_labels(result))
    ]
    ax.set(
        ylim=(0.0, 1.0), ylabel="state of charge SoC [-]", title="State of charge of the batteries"
    )
    ax.grid(alpha=0.3)
    _time_axis(ax, result, scale, unit)
    _legend(fig, handles + _mode_handles())
    return fig


def _battery_style_handles() -> list[Line2D]:
    return [
        Line2D([], [], color="0.3", linewidth=1.3, label="actual $i_{batt}$"),
        Line2D([], [], color="0.3", linestyle="--", linewidth=1.3, label="reference $i_{ref}$"),
    ]


def plot_battery_currents(result: MicrogridResult) -> Figure:
    """Battery currents (A, > 0: discharging) vs time (Figs. 8.1.4, 8.1.6); for the converter
    plant also the controller's references i_ref, dashed in the same colours (Fig. 8.1.8)."""
    fig = Figure(figsize=(10.0, 4.8), layout="constrained")
    ax = fig.add_subplot()
    scale, unit = time_unit(_duration_s(result))
    i_batt = np.asarray(result.i_batt, dtype=float)
    t = _time(result, len(i_batt), scale)
    _shade_modes(ax, result, scale)
    colors = _cycle(TAB10, i_batt.shape[1])
    converter = result.plant == "converter"
    handles = []
    for i, label in enumerate(battery_labels(result)):
        handles.append(_plot(ax, t, i_batt[:, i], color=colors[i], linewidth=1.3, label=label))
        if converter:
            i_ref = np.asarray(result.i_ref[:, i], dtype=float)
            _plot(ax, t[: len(i_ref)], i_ref, color=colors[i], linestyle="--", linewidth=1.1)
    ax.axhline(0.0, color="k", linewidth=0.7, zorder=1.5)
    title = "Battery currents" + (" and converter references" if converter else "")
    ax.set(ylabel="battery current [A]  (> 0: discharging)", title=title)
    ax.grid(alpha=0.3)
    _time_axis(ax, result, scale, unit)
    if converter:
        handles += _battery_style_handles()
    _legend(fig, handles + _mode_handles())
    return fig


def plot_battery_currents_zoom(
    result: MicrogridResult, duration_s: float = 0.05, min_samples: int = 10
) -> Figure:
    """The first `duration_s` s (round(duration_s / dt_s) samples, at least `min_samples`) of
    the battery currents and their references, every sample marked, and the tracking error
    i_batt - i_ref below: how many samples the converters' PI loops take to follow a new
    reference (Fig. 8.1.8). Time in ms when the window is 2 s or shorter."""
    t_all = np.asarray(result.time, dtype=float)
    n = max(int(round(duration_s / result.dt_s)), min_samples)
    n = min(n, len(t_all), len(result.i_batt), len(result.i_ref))
    t = t_all[:n]
    span = float(t[-1] - t[0]) if n > 1 else 0.0
    scale, unit = (1e-3, "ms") if span <= 2.0 else (1.0, "s")
    i_batt = np.asarray(result.i_batt[:n], dtype=float)
    i_ref = np.asarray(result.i_ref[:n], dtype=float)
    fig = Figure(figsize=(10.0, 6.5), layout="constrained")
    ax_i, ax_e = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    colors = _cycle(TAB10, i_batt.shape[1])
    handles = []
    for i, label in enumerate(battery_labels(result)):
        kw = {"color": colors[i], "markersize": 3.5}
        handles.append(
            ax_i.plot(t / scale, i_batt[:, i], "o-", linewidth=1.2, label=label, **kw)[0]
        )
        ax_i.plot(t / scale, i_ref[:, i], "x--", linewidth=1.0, **kw)
        ax_e.plot(t / scale, i_batt[:, i] - i_ref[:, i], "o-", linewidth=1.0, **kw)
    for ax in (ax_i, ax_e):
        ax.axhline(0.0, color="k", linewidth=0.7, zorder=1.5)
        ax.grid(alpha=0.3)
    step = f", {1e3 * result.dt_s:g} ms per sample" if result.dt_s < 1.0 else ""
    ax_i.set(
        ylabel="battery current [A]  (> 0: discharging)",
        title=f"Current tracking of the converters, first {n} samples{step}",
    )
    ax_e.set(ylabel="$i_{batt} - i_{ref}$ [A]", title="Tracking error")
    ax_e.set_xlabel(f"time [{unit}]")
    ax_e.set_xlim(t[0] / scale, t[-1] / scale)
    handles += [
        Line2D([], [], color="0.3", marker="o", markersize=3.5, label="actual $i_{batt}$"),
        Line2D(
            [],
            [],
            color="0.3",
            marker="x",
            linestyle="--",
            markersize=3.5,
            label="reference $i_{ref}$",
        ),
    ]
    _legend(fig, handles)
    return fig


def plot_res_currents(result: MicrogridResult) -> Figure:
    """RES currents (Fig. 8.1.7). Top: each source's supplied current (solid) and available
    MPPT current (dotted, same colour). Bottom: the sum of the supplied currents vs the load."""
    fig = Figure(figsize=(10.0, 6.5), layout="constrained")
    ax_s, ax_l = fig.subplots(2, 1, sharex=True)
    scale, unit = time_unit(_duration_s(result))
    i_res = np.asarray(result.i_res, dtype=float)
    available = np.asarray(result.available, dtype=float)
    load = np.asarray(result.load, dtype=float)
    t = _time(result, len(i_res), scale)
    colors = _cycle(_SOURCE_COLORS, i_res.shape[1])
    for ax in (ax_s, ax_l):
        _shade_modes(ax, result, scale)
        ax.grid(alpha=0.3)
    handles = []
    for j, label in enumerate(_source_labels(result)):
        handles.append(_plot(ax_s, t, i_res[:, j], color=colors[j], linewidth=1.3, label=label))
        _plot(ax_s, t, available[:, j], color=colors[j], linestyle=":", linewidth=1.6)
    handles += [
        Line2D([], [], color="0.3", linewidth=1.3, label="supplied"),
        Line2D([], [], color="0.3", linestyle=":", linewidth=1.6, label="available (MPPT)"),
    ]
    handles += [
        _plot(ax_l, t, load, color=LOAD_COLOR, linewidth=1.4, label="$I_{demand}$ (load)"),
        _plot(
            ax_l,
            t,
            i_res.sum(axis=1),
            color=SUPPLIED_COLOR,
            linestyle="--",
            linewidth=1.3,
            label="RES supplied, sum",
        ),
    ]
    ax_s.set(ylabel="source current [A]", title="Currents of the RES units")
    ax_l.set(ylabel="current [A]", title="Sum of the RES currents and the load")
    for ax in (ax_s, ax_l):
        ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
    _time_axis(ax_l, result, scale, unit)
    _legend(fig, handles + _mode_handles())
    return fig


def plot_bus_voltage(
    result: MicrogridResult,
    other: MicrogridResult | None = None,
    labels: tuple[str, str] = _DEFAULT_LABELS,
) -> Figure:
    """DC bus voltage (V) vs time with the nominal voltage; with `other` (e.g. the same run with
    voltage regulation) both runs, labelled `labels` (the legend is titled "voltage regulation"
    for the default labels ("without", "with")).

    Top: V_bus over its full range (spikes included). Bottom: V_bus - V_nom with the y axis
    zoomed on the 0.1-99.9 percentiles of all samples, so that a slow drift stays readable
    next to short spikes (those are clipped there, see the top panel).
    """
    fig = Figure(figsize=(10.0, 6.0), layout="constrained")
    ax, ax_d = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    runs = [result] if other is None else [result, other]
    scale, unit = time_unit(max(_duration_s(r) for r in runs))
    v_nom = result.v_nom_v
    if other is None:
        styles = [("tab:blue", "$V_{bus}$")]
    else:
        styles = [
            ("tab:red", f"$V_{{bus}}$, {labels[0]}"),
            ("tab:blue", f"$V_{{bus}}$, {labels[1]}"),
        ]
    handles = []
    deviations = []
    for run, (color, label) in zip(runs, styles, strict=True):
        v = np.asarray(run.v_bus, dtype=float)
        t = _time(run, len(v), scale)
        handles.append(_plot(ax, t, v, color=color, linewidth=1.2, label=label))
        _plot(ax_d, t, v - v_nom, color=color, linewidth=1.2)
        deviations.append(v - v_nom)
    handles.append(
        ax.axhline(
            v_nom, color="k", linestyle="--", linewidth=1.0, label=f"$V_{{nom}}$ = {v_nom:g} V"
        )
    )
    ax_d.axhline(0.0, color="k", linestyle="--", linewidth=1.0)
    lo, hi = np.nanpercentile(np.concatenate(deviations), [0.1, 99.9])
    lo, hi = min(float(lo), 0.0), max(float(hi), 0.0)
    pad = 0.08 * (hi - lo) if hi > lo else 0.05
    ax_d.set_ylim(lo - pad, hi + pad)
    t0 = min(float(r.time[0]) for r in runs)
    t1 = max(float(r.time[0]) + _duration_s(r) for r in runs)
    ax_d.set_xlim(t0 / scale, t1 / scale)
    if unit == "h":
        ax_d.xaxis.set_major_locator(MaxNLocator(steps=[1, 2, 3, 6, 10]))
    default_labels = other is not None and tuple(labels) == _DEFAULT_LABELS
    title = "DC bus voltage"
    if other is not None:
        title += f": {labels[0]} vs {labels[1]}" + (" voltage regulation" if default_labels else "")
    ax.set(ylabel="bus voltage [V]", title=title)
    ax_d.set(
        xlabel=f"time [{unit}]",
        ylabel="$V_{bus} - V_{nom}$ [V]",
        title="Deviation from nominal, y zoomed on the 0.1-99.9 % percentiles",
    )
    for a in (ax, ax_d):
        a.grid(alpha=0.3)
    _legend(fig, handles, title="voltage regulation" if default_labels else None)
    return fig


def plot_mode_timeline(result: MicrogridResult) -> Figure:
    """Operating mode over time, one lane per mode 1-4 (broken_barh), with the fraction of the
    run's time in each mode written at the right of its lane (see `mode_fractions`)."""
    fig = Figure(figsize=(10.0, 2.8), layout="constrained")
    ax = fig.add_subplot()
    scale, unit = time_unit(_duration_s(result))
    fractions = mode_fractions(result)
    for k, ranges in mode_intervals(result).items():
        y = 4 - k
        if len(ranges):
            ax.broken_barh(
                ranges / scale,
                (y - 0.35, 0.7),
                facecolors=[MODE_BAR_COLORS[k]],
                edgecolors="none",
                linewidth=0.0,
            )
        ax.text(
            1.01,
            y,
            f"{100.0 * fractions[k]:.1f} %",
            transform=ax.get_yaxis_transform(),
            va="center",
            ha="left",
            fontsize=9,
        )
    ax.set_yticks([4 - k for k in MODES], [_mode_label(k) for k in MODES])
    ax.set_ylim(-0.6, 3.6)
    ax.tick_params(axis="y", length=0)
    ax.grid(axis="x", alpha=0.3)
    ax.text(1.01, 1.0, "share of\ntime", transform=ax.transAxes, va="bottom", fontsize=8)
    ax.set_title("Operating mode over time")
    _time_axis(ax, result, scale, unit)
    return fig


def plot_run_current_loop(result: MicrogridResult) -> Figure:
    """`plots.converter.plot_current_loop` of the loop a converter-plant run used (its
    converter and PI, from `MicrogridResult.current_loop`) beside the slow filter with the same
    plant gain K and PI.

    Raises ValueError if the result records no current loop (ideal converters).
    """
    # imported here: the loop analysis loads python-control, which the other figures skip
    from mascot.controllers.current_loop import loop_analysis
    from mascot.models.converter import SLOW_FILTER
    from mascot.plots.converter import plot_current_loop

    loop = result.current_loop()
    if loop is None:
        raise ValueError("the result records no current loop (ideal converters)")
    params, gains = loop
    slow = replace(SLOW_FILTER, gain_a=params.gain_a)
    return plot_current_loop(loop_analysis(params, gains), loop_analysis(slow, gains))


def save_microgrid_plots(result: MicrogridResult, out_dir: str | Path) -> list[Path]:
    """Write the microgrid figures as PNGs (dpi 130) into `out_dir`; return their paths.

    currents_day, soc, battery_currents (+ battery_currents_zoom for the converter plant),
    res_currents, bus_voltage and mode_timeline (+ current_loop when the result records the
    converter plant's current loop, `plot_run_current_loop`).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    builders: dict[str, Callable[[], Figure]] = {
        "currents_day.png": lambda: plot_currents_day(result),
        "soc.png": lambda: plot_soc(result),
        "battery_currents.png": lambda: plot_battery_currents(result),
    }
    if result.plant == "converter":
        builders["battery_currents_zoom.png"] = lambda: plot_battery_currents_zoom(result)
    builders |= {
        "res_currents.png": lambda: plot_res_currents(result),
        "bus_voltage.png": lambda: plot_bus_voltage(result),
        "mode_timeline.png": lambda: plot_mode_timeline(result),
    }
    if result.current_loop() is not None:
        # imported here: the loop analysis loads python-control, which the other figures skip
        builders["current_loop.png"] = lambda: plot_run_current_loop(result)
    return save_figures(builders, out)
