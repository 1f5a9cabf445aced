"""Thesis ch. 8 claims and invariants on closed-loop microgrid runs, with exact readings and
with the sensor model (quantised, noisy, offset readings of the bus and the currents)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mascot.controllers.consensus import MODE_CHARGE, MODE_CURTAIL, MODE_DEFICIT
from mascot.models.sensors import SensorNoise
from mascot.run.pipeline import simulate
from mascot.run.scenarios import load_scenario, parse_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR

SENSORS = "sensors.enabled=true"


def run(name, *overrides):
    return simulate(load_scenario(EXPERIMENTS_DIR / f"{name}.toml", list(overrides)))


def scenario(name, *overrides):
    return load_scenario(EXPERIMENTS_DIR / f"{name}.toml", list(overrides))


def circulating_samples(i_batt):
    """Samples where one battery charges (< -1 mA) while another discharges (> 1 mA)."""
    return int(np.sum((i_batt.max(axis=1) > 1e-3) & (i_batt.min(axis=1) < -1e-3)))


def mode_called_for(sc, r):
    """The mode each sample's true demand calls for, and that demand (A): the load minus the
    available RES current, plus the voltage loop's C_bus (V_nom - V) / tau (what the
    controller is meant to add), evaluated at the true bus voltage."""
    demand = r.load - r.available.sum(axis=1)
    tau = sc.voltage_tau_s()
    if tau is not None:
        demand = demand + sc.grid.c_bus_f * (r.v_nom_v - r.v_bus) / tau
    full = r.soc.min(axis=1) >= 1.0
    mode = np.where(demand > 0, MODE_DEFICIT, np.where(full, MODE_CURTAIL, MODE_CHARGE))
    return mode, demand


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
    # Steps after which the reference holds for 8 samples: the start (0 -> 10 A of deficit)
    # and the reversal to the surplus (after the interlock's hold); the consensus weights
    # may add more.
    clean = [k for k in steps if np.all(np.abs(np.diff(r.i_ref[k : k + 8], axis=0)) <= 1e-6)]
    assert any(r.i_ref[k].sum() > 5 for k in clean) and any(r.i_ref[k].sum() < -5 for k in clean)
    for k in clean:
        target = r.i_ref[k]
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


def test_reproduce_ch8_writes_its_report(run_study, tmp_path):
    summary, _ = run_study("ch8", tmp_path, quick=True)
    loops = summary["current_loop"]
    fast = loops["fast: 10 uH / 10 uF, K = 25"]
    assert fast["stable"] and fast["settling_samples"] == 3
    assert not loops["slow: 1 mH / 1 mF, K = 25"]["stable"]
    assert "Current loop" in (tmp_path / "report.md").read_text()
    assert (tmp_path / "bus_voltage_comparison.png").is_file()
    for name in ("example1", "example2", "example3"):
        assert (tmp_path / name / "soc.png").is_file()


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


# ---- exact readings: what the sensor model must not change ---------------------------------

# Recorded before the sensor model existed (commit 6e89a9b): Example 1's first 2 h (Mode 2,
# ideal plant) and Example 3 (converter plant, Modes 2 and 3).
BEFORE_SENSORS = {
    "ch8_example1_day": (
        ["simulation.duration_s=7200"],
        [0.7086370529302547, 0.5, 0.6645208931259579, 0.6865789730281023, 0.6],
        1.098075293549499,
        338821.2753178971,
    ),
    "ch8_example3_converter": (
        [],
        [0.4899920817941688, 0.5966428479917899, 0.3829442129629266],
        2.602289828738698,
        146386.67035590258,
    ),
}


@pytest.mark.parametrize("name", list(BEFORE_SENSORS))
def test_disabled_sensors_give_the_numbers_from_before_the_sensor_model(name):
    sets, soc_final, max_dev, v_sum = BEFORE_SENSORS[name]
    out = run(name, *sets)
    # the same arithmetic in the same order: equal to round-off (1e-11 allows another CPU's
    # libm and SIMD paths: an AMD EPYC gave 2.2e-13 on the bus-voltage sum over the day); a
    # reading that leaked through would move these by > 1e-6
    np.testing.assert_allclose(out.result.soc_final, soc_final, rtol=1e-11, atol=0)
    assert out.metrics["bus_voltage_max_dev_v"] == pytest.approx(max_dev, rel=1e-11)
    assert out.result.v_bus.sum() == pytest.approx(v_sum, rel=1e-11)
    # disabled means inert: other sensor parameters change nothing
    noisy = run(name, *sets, "sensors.current_offset_a=1.0", "sensors.voltage_noise_v=0.5")
    np.testing.assert_array_equal(noisy.result.v_bus, out.result.v_bus)
    np.testing.assert_array_equal(noisy.result.i_batt, out.result.i_batt)


def test_two_admissible_gains_give_the_same_run():
    """With (8.12) normalised over the participants g cancels (docs/thesis-notes.md): any
    admissible gain gives the same currents and SoCs, to round-off."""
    a = run("ch8_example1_day", "simulation.duration_s=7200", "consensus.gain=0.25")
    b = run("ch8_example1_day", "simulation.duration_s=7200", "consensus.gain=0.01")
    np.testing.assert_allclose(a.result.i_batt, b.result.i_batt, rtol=0, atol=1e-12)  # 1 pA
    np.testing.assert_allclose(a.result.soc, b.result.soc, rtol=0, atol=1e-15)
    assert np.abs(a.result.i_batt).max() > 1.0  # the batteries did work


# ---- sensors on: DC-bus signalling exercised ------------------------------------------------


@pytest.fixture(scope="module")
def example1_sensors():
    sc = scenario("ch8_example1_day", SENSORS)
    return sc, simulate(sc)


def test_sensors_example1_reaches_consensus_without_circulating_current(example1_sensors, example1):
    sc, out = example1_sensors
    m, r = out.metrics, out.result
    assert m["load_estimate_error_a"]["p95"] > 0.02  # the signalling is exercised (> 20 mA)
    assert m["consensus_time_s"] is not None
    # (8.12) acts on the sign of I_error only, so errors of ~0.1 A barely move the consensus
    assert m["consensus_time_s"] == pytest.approx(example1.metrics["consensus_time_s"], rel=0.01)
    assert m["soc_spread_final"] < 1e-3
    assert circulating_samples(r.i_batt) == 0 and m["circulating_current_events"] == 0
    assert m["unserved_energy_wh"] == 0.0
    assert np.all((r.soc >= 0.0) & (r.soc <= 1.0))
    # the voltage loop keeps the bus inside the voltage sensor's 0..60 V range (beyond it the
    # readings saturate and the loop is blind); it cannot do much better at dT = 1 s
    assert m["bus_voltage_max_dev_v"] < 60.0 - sc.grid.v_nom_v


def test_sensors_example1_estimate_error_flows_into_the_bus(example1_sensors):
    """The plant integrates the true currents: the bus charge is exactly what the dispatch
    (made from the estimate) and the true load put on it. Over a run the window terms
    telescope: C (V_T - V_0) = dT sum(net) + window (I_0 - I_(T-1))."""
    sc, out = example1_sensors
    r = out.result
    net = r.i_res.sum(axis=1) + r.i_batt.sum(axis=1) + r.shed - r.load
    supplied = r.i_res.sum(axis=1) + r.i_batt.sum(axis=1)
    lhs = sc.grid.c_bus_f * (r.v_bus[-1] - r.v_bus[0])
    rhs = sc.simulation.dt_s * net[:-1].sum() + sc.signalling_window_s() * (
        r.available[0].sum() - supplied[-2]
    )
    assert lhs == pytest.approx(rhs, abs=1e-9)  # 1 nC
    # the mismatch is the estimate's error, not hidden: its rms is of the error's size
    assert np.sqrt(np.mean(net**2)) > 0.3 * out.metrics["load_estimate_error_a"]["p50"]


def test_sensors_example1_modes_follow_the_true_imbalance(example1_sensors):
    sc, out = example1_sensors
    r, err = out.result, out.metrics["load_estimate_error_a"]
    # the error's tail is short (quantised Gaussian readings): 3 x p95 bounds every error
    assert err["max"] < 3 * err["p95"]
    called_for, demand = mode_called_for(sc, r)
    clear = np.abs(demand) > 3 * err["p95"]
    assert clear.sum() > 50_000  # most of the day
    assert np.array_equal(r.mode[clear], called_for[clear])
    assert set(np.unique(r.mode[clear])) == {MODE_DEFICIT, MODE_CHARGE}


def test_sensors_example2_mode4_when_all_batteries_are_full():
    sc = scenario("ch8_example2_mode4", SENSORS)
    out = simulate(sc)
    r, err = out.result, out.metrics["load_estimate_error_a"]
    assert np.allclose(r.soc_final, 1.0)
    called_for, demand = mode_called_for(sc, r)
    clear = np.abs(demand) > 3 * err["p95"]
    full = r.soc.min(axis=1) >= 1.0
    assert (clear & full).sum() > 3600
    assert np.all(r.mode[clear & full] == MODE_CURTAIL)
    assert np.array_equal(r.mode[clear], called_for[clear])
    mode4 = r.mode == MODE_CURTAIL
    assert np.all(r.i_batt[mode4] == 0.0)  # full batteries carry no current
    # (8.9): the sources follow the *estimated* demand (load + voltage loop), so they miss
    # the true one by the estimate's error at most
    wanted = demand[mode4] + r.available[mode4].sum(axis=1)
    assert np.abs(r.i_res[mode4].sum(axis=1) - wanted).max() <= err["max"] + 0.01  # 10 mA
    assert out.metrics["curtailed_energy_wh"] > 0


def test_sensors_example3_converters_keep_the_claims():
    sc = scenario("ch8_example3_converter", SENSORS)
    out = simulate(sc)
    r, m, err = out.result, out.metrics, out.metrics["load_estimate_error_a"]
    assert err["p95"] > 0.1  # C_bus / Ts = 20 A/V times the voltage readings' error
    assert circulating_samples(r.i_batt) == 0 and m["circulating_current_events"] == 0
    called_for, demand = mode_called_for(sc, r)
    # the converter loop's estimate is the previous sample's load: skip the samples at which
    # the load steps by more than the margin (once here, by 12 A), and the first one (with no
    # sample before it, the estimate takes the sources' current: a balanced bus)
    stepped = np.r_[True, np.abs(np.diff(r.load)) > 3 * err["p95"]]
    assert stepped.sum() == 2
    clear = (np.abs(demand) > 3 * err["p95"]) & ~stepped
    assert clear.sum() > 2900  # of 3000 samples
    assert np.array_equal(r.mode[clear], called_for[clear])
    spread = r.soc.max(axis=1) - r.soc.min(axis=1)
    assert spread[-1] < 0.6 * spread[0]  # still converging as fast as with exact readings


@pytest.mark.parametrize("plant", ["ideal", "converter"])
def test_a_current_sensor_offset_settles_the_bus_at_offset_tau_over_c(tmp_path, plant):
    """Constant load, constant sun, no noise: the readings err by a constant e_I (offsets and
    quantisation of the summed currents), so the dispatch puts e_I on the bus until the
    voltage loop's C (V_nom - V_read) / tau cancels it: V_read = V_nom + e_I tau / C, with
    V_read the voltage sensor's reading of the bus (its own offset included)."""
    (tmp_path / "day.csv").write_text("time_s,demand_a,pv1,pv2,wind\n0,10,4,0,0\n60,10,4,0,0\n")
    dt = 1.0 if plant == "ideal" else 1e-3
    sc = parse_scenario(
        {
            "kind": "microgrid",
            "seed": 3,
            "simulation": {"plant": plant, "dt_s": dt, "duration_s": 30.0},
            "grid": {"batteries": {"capacity_ah": [50.0, 100.0], "soc0": [0.8, 0.8]}},
            "profiles": {"source": "file", "file": str(tmp_path / "day.csv")},
            "sensors": {"enabled": True, "current_noise_a": 0.0, "voltage_noise_v": 0.0,
                        "current_offset_a": 0.05, "voltage_offset_v": 0.2},
        }
    )  # fmt: skip
    r = simulate(sc).result
    p = sc.sensors.params()
    _, v_lsb, i_lo, i_lsb, top = p.quantiser()
    offsets = SensorNoise(p, 3 + 2, sc.seed).offsets  # the run's: [V, pv1, pv2, wind, b1, b2]
    currents = np.r_[r.i_res[-1], r.i_batt[-1]]
    read = i_lo + i_lsb * np.clip(np.floor((currents + offsets[1:] - i_lo) / i_lsb + 0.5), 0, top)
    e_i = (read - currents).sum()
    assert abs(e_i) > 0.02  # a real offset to settle (50 mA per sensor)
    v_read = r.v_bus[-1] + offsets[0]
    expected = sc.grid.v_nom_v + e_i * sc.voltage_tau_s() / sc.grid.c_bus_f
    assert v_read == pytest.approx(expected, abs=v_lsb)  # within one step of the converter
    assert abs(r.v_bus[-1] - sc.grid.v_nom_v) > 0.05  # and the bus did move (nothing hidden)


@pytest.mark.slow
def test_full_day_at_converter_level_with_sensors():
    """The finding's other half: at Ts = 1 ms the same sensors hold the bus (consecutive
    voltage errors telescope; the 50 Ts voltage loop closes the offsets)."""
    out = run("ch8_fullday_converter", SENSORS)
    m = out.metrics
    assert m["load_estimate_error_a"]["p95"] > 0.1  # exercised: 20 A/V x the voltage readings
    assert m["circulating_current_events"] == 0
    assert m["consensus_time_s"] is not None and m["consensus_time_s"] < 86400
    assert m["unserved_energy_wh"] == 0.0
    assert m["bus_voltage_max_dev_v"] < 0.5  # 0.25 V measured, against 2.2 V with exact readings
