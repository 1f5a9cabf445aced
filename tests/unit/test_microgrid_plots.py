"""Tests of the microgrid figures on synthetic runs (ideal and converter plants)."""

from __future__ import annotations

import dataclasses
import inspect
import time
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from PIL import Image

from mascot.systems.microgrid import plots as mg
from mascot.systems.microgrid.plots import (
    battery_labels,
    decimate_minmax,
    mode_fractions,
    mode_intervals,
    plot_battery_currents,
    plot_bus_voltage,
    plot_currents_day,
    plot_mode_timeline,
    plot_soc,
    save_microgrid_plots,
)
from mascot.systems.microgrid.result import MicrogridResult

matplotlib.use("Agg")

V_NOM = 48.0
CAPACITY_AH = np.array([50.0, 100.0, 150.0])
COMMON = {
    "currents_day.png",
    "soc.png",
    "battery_currents.png",
    "res_currents.png",
    "bus_voltage.png",
    "mode_timeline.png",
}


def totals(n_batteries: int, mode_time_s=()) -> dict[str, object]:
    """Running totals of a hand-made trace. The figures read only `totals_mode_time_s` (empty:
    the fractions of time come from the trace); the rest is NaN."""
    nan = float("nan")
    return {
        "totals_duration_s": nan,
        "totals_circulating_events": 0,
        "totals_circulating_events_reference": 0,
        "totals_max_residual_a": nan,
        "totals_max_dev_v": nan,
        "totals_shed_ah": nan,
        "totals_curtailed_ah": nan,
        "totals_charge_ah": np.full(n_batteries, nan),
        "totals_mode_time_s": np.asarray(mode_time_s, dtype=float),
        "totals_load_estimate_error_a": np.full(3, nan),
    }


def ideal_result(n_samples: int = 2000, dt: float = 1.0, seed: int = 0) -> MicrogridResult:
    """N = 3 batteries, M = 3 sources; quarters of the run in modes 1, 2, 3, 4 (plus noise)."""
    rng = np.random.default_rng(seed)
    t = dt * np.arange(n_samples)
    x = np.arange(n_samples) / n_samples
    mode = 1 + np.minimum((4 * x).astype(np.int64), 3)
    load = 30.0 + 8.0 * np.sin(2 * np.pi * x) + rng.normal(0.0, 0.3, n_samples)
    error = np.select([mode == 1, mode == 2, mode == 3], [0.0, 12.0, -15.0], -25.0)
    available = (load - error)[:, None] * np.array([0.5, 0.3, 0.2])[None, :]
    i_res = available.copy()
    i_batt = np.zeros((n_samples, 3))
    weights = CAPACITY_AH / CAPACITY_AH.sum()
    i_batt[mode == 2] = 12.0 * weights
    i_batt[mode == 3] = -15.0 * weights
    curtail = mode == 4
    i_res[curtail] = load[curtail, None] * np.array([0.5, 0.3, 0.2])[None, :]
    soc0 = np.array([0.3, 0.6, 0.9])
    soc = np.clip(soc0 - np.cumsum(i_batt, axis=0) * dt / (CAPACITY_AH * 3600.0) * 40.0, 0, 1)
    soc[curtail] = 1.0
    v_bus = V_NOM + np.cumsum(rng.normal(0.0, 0.01, n_samples))
    v_bus[n_samples // 3] += 0.8  # a one-sample spike
    shed = np.where(mode == 2, np.maximum(load - 36.0, 0.0) * 0.1, 0.0)
    return MicrogridResult(
        time=t,
        soc=soc,
        v_bus=v_bus,
        i_batt=i_batt,
        i_ref=i_batt.copy(),
        i_res=i_res,
        available=available,
        load=load,
        shed=shed,
        mode=mode,
        capacity_ah=CAPACITY_AH,
        soc_final=soc[-1],
        dt_s=dt,
        plant="ideal",
        v_nom_v=V_NOM,
        res_names=("PV", "wind", "PV 2"),
        **totals(3),
    )


def converter_result(n_samples: int = 600, ts: float = 1e-3) -> MicrogridResult:
    """3 batteries whose currents follow step references with a first-order lag (5 samples)."""
    t = ts * np.arange(n_samples)
    mode = np.where(t < 0.3, 2, 3)
    i_ref = np.where((t < 0.3)[:, None], [[2.0, 3.0, 5.0]], [[-1.0, -2.5, -4.0]])
    i_ref[:1] = 0.0
    i_batt = np.zeros_like(i_ref)
    for k in range(1, n_samples):
        i_batt[k] = i_batt[k - 1] + 0.45 * (i_ref[k - 1] - i_batt[k - 1])
    load = np.where(t < 0.3, 15.0, 2.0)
    available = np.tile([[3.0, 2.0, 0.0]], (n_samples, 1))
    soc = np.array([0.5, 0.8, 0.3]) - np.cumsum(i_batt, axis=0) * ts / 36.0
    v_bus = V_NOM + 0.2 * np.exp(-t / 0.01) * np.sin(t * 900.0)
    capacity = np.array([0.01, 0.02, 0.05])
    return MicrogridResult(
        time=t,
        soc=soc,
        v_bus=v_bus,
        i_batt=i_batt,
        i_ref=i_ref,
        i_res=available.copy(),
        available=available,
        load=load,
        shed=np.zeros(n_samples),
        mode=mode,
        capacity_ah=capacity,
        soc_final=soc[-1],
        dt_s=ts,
        plant="converter",
        v_nom_v=V_NOM,
        res_names=(),
        **totals(3, mode_time_s=[0.0, 0.0, 0.3, 0.3, 0.0]),
    )


@pytest.fixture(scope="module")
def ideal() -> MicrogridResult:
    return ideal_result()


@pytest.fixture(scope="module")
def converter() -> MicrogridResult:
    return converter_result()


def _check_png(path: Path) -> None:
    with Image.open(path) as image:
        image.verify()
    with Image.open(path) as image:
        assert image.format == "PNG"
        assert image.width > 300 and image.height > 300
        pixels = np.asarray(image.convert("RGB"), dtype=np.uint32)
    assert pixels.std() > 5.0  # not blank
    packed = (pixels[..., 0] << 16) | (pixels[..., 1] << 8) | pixels[..., 2]
    assert len(np.unique(packed)) > 20  # lines, shading and text, not a flat fill


def _legend_texts(fig) -> list[str]:
    return [text.get_text() for legend in fig.legends for text in legend.get_texts()]


def test_save_writes_every_figure_for_the_ideal_plant(ideal, tmp_path):
    paths = save_microgrid_plots(ideal, tmp_path)
    assert {p.name for p in paths} == COMMON
    for path in paths:
        _check_png(path)


def test_save_adds_the_zoom_figure_for_the_converter_plant(converter, tmp_path):
    paths = save_microgrid_plots(converter, tmp_path)
    assert {p.name for p in paths} == COMMON | {"battery_currents_zoom.png"}
    for path in paths:
        _check_png(path)


def test_battery_labels_carry_the_capacity(ideal):
    assert battery_labels(ideal) == [
        "battery 1 (50 Ah)",
        "battery 2 (100 Ah)",
        "battery 3 (150 Ah)",
    ]
    assert "battery 2 (100 Ah)" in _legend_texts(plot_soc(ideal))


def test_currents_day_has_the_mode_legend_and_the_error(ideal):
    fig = plot_currents_day(ideal)
    texts = _legend_texts(fig)
    for label in (
        "mode 1: balanced",
        "mode 2: deficit",
        "mode 3: charging",
        "mode 4: curtailing",
    ):
        assert label in texts
    error = next(line for line in fig.axes[1].lines if "I_{error}" in line.get_label())
    # ideal_result makes the sources' available currents sum to load - error, with the error
    # 0, +12 (deficit), -15 (charging) and -25 A (curtailing) in the four quarters.
    expected = np.repeat([0.0, 12.0, -15.0, -25.0], 500)
    np.testing.assert_allclose(error.get_ydata(), expected, atol=1e-9)  # 1 nA


def test_time_axis_is_in_hours_from_two_hours_on(ideal):
    assert plot_soc(ideal).axes[0].get_xlabel() == "time [s]"
    day = ideal_result(n_samples=7200)
    assert plot_soc(day).axes[0].get_xlabel() == "time [h]"
    assert plot_soc(day).axes[0].get_xlim()[1] == pytest.approx(2.0)


def test_soc_lines_follow_their_batteries_on_a_zero_to_one_axis(ideal):
    ax = plot_soc(ideal).axes[0]
    assert ax.get_ylim() == (0.0, 1.0)
    lines = {ln.get_label(): ln for ln in ax.lines}
    # The batteries start at 0.3, 0.6 and 0.9: each label carries its own battery's trace.
    for i, label in enumerate(battery_labels(ideal)):
        assert lines[label].get_ydata()[0] == pytest.approx([0.3, 0.6, 0.9][i])
        np.testing.assert_array_equal(lines[label].get_ydata(), ideal.soc[:, i])


def test_references_are_dashed_only_for_the_converter_plant(ideal, converter):
    def dashed(result):
        return [
            ln for ln in plot_battery_currents(result).axes[0].lines if ln.get_linestyle() == "--"
        ]

    assert dashed(ideal) == []
    lines = dashed(converter)
    assert len(lines) == 3
    np.testing.assert_allclose(lines[1].get_ydata(), converter.i_ref[:, 1])


def test_bus_voltage_comparison_draws_both_runs(ideal):
    other = ideal_result(seed=1)
    fig = plot_bus_voltage(ideal, other)
    labels = [ln.get_label() for ln in fig.axes[0].lines]
    assert labels == ["$V_{bus}$, without", "$V_{bus}$, with", "$V_{nom}$ = 48 V"]
    assert len(plot_bus_voltage(ideal).axes[0].lines) == 2
    # The one-sample spike (+0.8 V on a 10 mV random walk) shows in full on top and is clipped
    # by the percentile zoom of the deviation panel below.
    ax, ax_d = plot_bus_voltage(ideal).axes
    spike = ideal.v_bus.max()
    assert ax.get_ylim()[1] >= spike
    assert ax_d.get_ylim()[1] < spike - V_NOM - 0.3  # V


def test_mode_intervals_and_fractions(ideal, converter):
    intervals = mode_intervals(ideal)
    for k in range(1, 5):
        assert intervals[k].shape == (1, 2)
        assert intervals[k][0, 0] == pytest.approx(500.0 * (k - 1))
        assert intervals[k][0, 1] == pytest.approx(500.0)
    assert mode_fractions(ideal) == pytest.approx({1: 0.25, 2: 0.25, 3: 0.25, 4: 0.25})
    # the converter run's totals (every 1 ms sample) take precedence over the trace
    assert mode_fractions(converter) == pytest.approx({1: 0.0, 2: 0.5, 3: 0.5, 4: 0.0})
    texts = [t.get_text() for t in plot_mode_timeline(ideal).axes[0].texts]
    assert texts[:4] == ["25.0 %"] * 4  # one per lane, then the column header


def test_decimation_keeps_spikes_and_bounds_the_points():
    n = 86_400
    t = np.arange(n, dtype=float)
    y = np.sin(t / 5000.0)
    y[12_345] = 10.0
    y[54_321] = -10.0
    td, yd = decimate_minmax(t, y)
    assert len(yd) <= 2 * mg.ENVELOPE_BINS
    assert yd.max() == 10.0 and yd.min() == -10.0
    assert np.all(np.diff(td) >= 0.0)  # still in time order
    np.testing.assert_array_equal(yd, y[td.astype(int)])  # each kept sample at its own time
    short_t, short_y = decimate_minmax(t[:1000], y[:1000])
    np.testing.assert_array_equal(short_y, y[:1000])  # short traces are drawn as they are
    np.testing.assert_array_equal(short_t, t[:1000])


def test_a_day_of_samples_renders_fast(tmp_path):
    day = ideal_result(n_samples=86_400)
    start = time.perf_counter()
    paths = save_microgrid_plots(day, tmp_path)
    elapsed = time.perf_counter() - start
    assert len(paths) == 6
    assert elapsed < 10.0
    for path in paths:
        _check_png(path)


def test_the_module_never_uses_pyplot():
    source = inspect.getsource(mg)
    assert "matplotlib.pyplot" not in source and "import pyplot" not in source


def test_long_traces_are_drawn_decimated():
    day = ideal_result(n_samples=86_400)
    fig = plot_soc(day)
    for line in fig.axes[0].lines:
        assert len(line.get_xdata()) <= 2 * mg.ENVELOPE_BINS
    assert mode_fractions(day) == pytest.approx({k: 0.25 for k in range(1, 5)})


def test_a_trace_with_one_more_time_and_soc_sample_renders(ideal, tmp_path):
    # simulate_ideal returns time, soc and v_bus at the T + 1 step boundaries, currents per step
    n = len(ideal.load)
    longer = dataclasses.replace(
        ideal,
        time=np.arange(n + 1) * ideal.dt_s,
        soc=np.vstack([ideal.soc, ideal.soc[-1:]]),
        v_bus=np.append(ideal.v_bus, ideal.v_bus[-1]),
    )
    assert len(save_microgrid_plots(longer, tmp_path)) == 6
    assert mode_intervals(longer)[4][0, 1] == pytest.approx(500.0)
