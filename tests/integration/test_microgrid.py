"""Thesis ch. 8 claims and invariants on closed-loop microgrid runs."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mascot.apps.pipeline import simulate
from mascot.controllers.consensus import MODE_CURTAIL, MODE_DEFICIT
from mascot.scenarios.loading import load_scenario, parse_scenario
from mascot.scenarios.registry import EXPERIMENTS_DIR


def run(name, *overrides):
    return simulate(load_scenario(EXPERIMENTS_DIR / f"{name}.toml", list(overrides)))


@pytest.fixture(scope="module")
def example1():
    return run("ch8_example1_day")


def test_example1_reaches_consensus_and_moves_together(example1):
    r, m = example1.result, example1.metrics
    assert m["consensus_time_s"] is not None and m["consensus_time_s"] < 86400
    after = r.time >= m["consensus_time_s"]
    spread = r.soc.max(axis=1) - r.soc.min(axis=1)
    assert spread[after].max() < m["consensus_tolerance"]
    assert m["soc_spread_final"] < 1e-3
    assert m["circulating_current_events"] == 0
    assert m["unserved_energy_wh"] == 0.0


def test_example1_lowest_battery_does_not_discharge_while_others_are_above(example1):
    r = example1.result
    lowest = r.soc.argmin(axis=1)
    spread = r.soc.max(axis=1) - r.soc.min(axis=1)
    deficit = (r.mode == MODE_DEFICIT) & (spread > 1e-4)
    assert deficit.sum() > 1000  # the day has such hours
    assert np.all(r.i_batt[deficit, lowest[deficit]] <= 0.0)


def test_example1_charge_and_bus_balance(example1):
    m = example1.metrics
    assert m["charge_balance_error_ah"] < 1e-6  # Ah counted = C x SoC change, per battery
    # Only Mode 1's tolerance (1 mA) and the signalling window's rounding reach the bus.
    assert m["bus_balance_max_residual_a"] < 2e-3
    assert m["time_in_mode_s"]["mode_2"] > 0 and m["time_in_mode_s"]["mode_3"] > 0


def test_example2_batteries_fill_then_sources_share_the_load():
    out = run("ch8_example2_mode4")
    r, m = out.result, out.metrics
    assert np.allclose(r.soc_final, 1.0)
    mode4 = r.mode == MODE_CURTAIL
    assert m["time_in_mode_s"]["mode_4"] > 3600
    assert np.all(r.i_batt[mode4] == 0.0)  # full batteries carry no current
    assert np.allclose(r.i_res[mode4].sum(axis=1), r.load[mode4], atol=1e-9)  # RES = demand
    # (8.9): shares by rating wherever every source has its share available (at night the
    # PV units have none and the turbine carries the load alone).
    rating = np.array([10.0, 10.0, 5.0])
    wanted = r.load[:, None] * rating / rating.sum()
    enough = mode4 & np.all(r.available >= wanted, axis=1)
    assert enough.sum() > 3600
    assert np.allclose(r.i_res[enough], wanted[enough], atol=1e-9)
    assert m["curtailed_energy_wh"] > 0


def test_example3_converters_track_references_within_five_samples():
    out = run("ch8_example3_converter")
    r = out.result
    assert r.plant == "converter" and r.dt_s == pytest.approx(1e-3)
    steps = np.flatnonzero(np.abs(np.diff(r.i_ref, axis=0)).max(axis=1) > 0.5) + 1
    assert len(steps) >= 1
    for k in steps:
        target = r.i_ref[k]
        if np.any(np.abs(np.diff(r.i_ref[k : k + 8], axis=0)) > 1e-6):
            continue  # the reference moved again within the window
        # Within 5 samples every current is within 2 % of the step (or 20 mA) of its reference.
        size = np.abs(target - r.i_ref[k - 1])
        err = np.abs(r.i_batt[k + 5] - target)
        assert np.all(err <= np.maximum(0.02 * size, 0.02)), (k, err)
    assert out.metrics["circulating_current_events"] == 0
    spread = r.soc.max(axis=1) - r.soc.min(axis=1)
    assert spread[-1] < 0.6 * spread[0]  # converging
    assert np.all(np.diff(spread) <= 1e-9)  # never diverging


def test_voltage_regulation_keeps_the_bus_in_band_and_preserves_consensus(example1):
    reg = run("ch8_example1_day", "voltage_regulation.enabled=true")
    assert reg.metrics["bus_voltage_max_dev_v"] < 0.5 * example1.metrics["bus_voltage_max_dev_v"]
    assert reg.metrics["circulating_current_events"] == 0
    assert reg.metrics["consensus_time_s"] is not None


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(2, 6),
    seed=st.integers(0, 1000),
    peak=st.floats(5.0, 40.0),
    data=st.data(),
)
def test_invariants_on_random_grids(n, seed, peak, data):
    cap = data.draw(st.lists(st.floats(0.05, 300.0), min_size=n, max_size=n))
    soc0 = data.draw(st.lists(st.floats(0.0, 1.0), min_size=n, max_size=n))
    sc = parse_scenario(
        {
            "kind": "microgrid",
            "seed": seed,
            "simulation": {"dt_s": 5.0, "duration_s": 43200.0},
            "grid": {"batteries": {"capacity_ah": cap, "soc0": soc0}},
            "consensus": {"gain": 1.0 / (n - 1)},
            "profiles": {"source": "synthetic", "demand_peak_a": peak},
        }
    )
    out = simulate(sc)
    r, m = out.result, out.metrics
    assert np.all((r.soc >= 0.0) & (r.soc <= 1.0))
    assert m["circulating_current_events"] == 0
    # Each step: sources + batteries + shed = load, up to Mode 1's 1 mA tolerance.
    balance = r.i_res.sum(axis=1) + r.i_batt.sum(axis=1) + r.shed - r.load
    assert np.abs(balance).max() <= 1.5e-3
    assert m["charge_balance_error_ah"] <= 1e-9 * max(cap) + 1e-9


def test_reproduce_ch8_writes_its_report(tmp_path):
    from mascot.apps.reproduce import REPRODUCTIONS

    plan = REPRODUCTIONS["ch8"]
    report = plan.execute(plan.runs(), tmp_path, jobs=2)
    text = report.read_text()
    assert (
        "## Current loop" in text and "| fast: 10 uH / 10 uF, K = 25 | 15915 | True | 3 |" in text
    )
    assert (tmp_path / "bus_voltage_comparison.png").is_file()
    for run in ("example1", "example2", "example3"):
        assert (tmp_path / run / "soc.png").is_file()


@pytest.mark.slow
def test_full_day_at_converter_level():
    """Beyond the thesis: 86.4 M samples per battery at 1 ms, same consensus as at 1 s."""
    out = run("ch8_fullday_converter")
    m = out.metrics
    assert m["circulating_current_events"] == 0
    assert m["consensus_time_s"] is not None and m["consensus_time_s"] < 86400
    assert m["unserved_energy_wh"] == 0.0
    assert m["bus_voltage_max_dev_v"] < 5.0  # a few volts at most, for a few ms
    assert np.all((out.result.soc >= 0) & (out.result.soc <= 1))
