"""Demand and RES current profiles of the islanded DC microgrid (thesis ch. 8)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.environment.profile_csv import load_profile_csv, save_profile_csv
from mascot.environment.profiles import MAX_SAMPLES, DayProfiles
from mascot.environment.real_day import real_day, wind_power_fraction
from mascot.environment.synthetic_days import surplus_day, synthetic_day
from mascot.errors import ConfigError

pytest.importorskip("pvlib")
pytest.importorskip("demandlib")


@pytest.fixture(scope="module")
def day() -> DayProfiles:
    return real_day()


def small_profile(**overrides) -> DayProfiles:
    kwargs = dict(
        knots_s=np.array([0.0, 3600.0, 7200.0]),
        demand_knots_a=np.array([1.0, 2.0, 3.0]),
        res_knots_a=np.array([[0.0, 1.0], [5.0, 2.0], [10.0, 0.5]]),
        res_names=("pv1", "wind"),
        res_max_a=np.array([10.0, 5.0]),
    )
    kwargs.update(overrides)
    return DayProfiles(**kwargs)


# ------------------------------------------------------------------------------- real day


def test_real_day_shapes_and_names(day):
    assert day.res_names == ("pv1", "pv2", "wind")
    np.testing.assert_array_equal(day.res_max_a, [10.0, 10.0, 5.0])
    assert day.time_s.shape == (86400,)
    assert day.demand_a.shape == (86400,)
    assert day.res_available_a.shape == (86400, 3)
    assert day.knots_s.shape == (1441,)
    assert day.res_knots_a.shape == (1441, 3)
    np.testing.assert_array_equal(day.time_s[:3], [0.0, 1.0, 2.0])
    assert "723170TYA" in day.description and "SWX" in day.description
    assert not day.demand_a.flags.writeable


def test_real_day_demand_is_the_household_shape_scaled_to_its_peak(day):
    # (DayProfiles itself rejects negative currents and RES above rating, see test_validate_*.)
    assert day.demand_a.max() == pytest.approx(25.0, abs=1e-9)  # 1 nA
    # Another peak only rescales the same VDI 4655 day: 20 / 25 of every sample.
    lower = real_day(demand_peak_a=20.0)
    np.testing.assert_allclose(lower.demand_knots_a, 0.8 * day.demand_knots_a, atol=1e-9)
    # real_day's documented balance: with a 25 A peak the day's demand charge (about 100 Ah)
    # matches what the sources can give (about 103 Ah), to 2 Ah.
    assert day.demand_a.sum() * 1.0 / 3600 == pytest.approx(100.0, abs=2.0)  # Ah, dt = 1 s
    assert day.res_available_a.sum() * 1.0 / 3600 == pytest.approx(103.0, abs=2.0)


def test_real_day_pv_night_and_noon(day):
    hour = day.time_s / 3600
    pv = day.res_available_a[:, :2]
    night = (hour < 4) | (hour > 22)
    assert np.all(pv[night] == 0)
    noon = (hour >= 11.5) & (hour <= 13.5)
    assert np.all(pv[noon] > 1.0)
    # different azimuths (150 / 210 deg): units differ, the west one wins in the afternoon
    assert not np.array_equal(pv[:, 0], pv[:, 1])
    afternoon = (hour >= 15) & (hour <= 16)
    assert pv[afternoon, 1].mean() > pv[afternoon, 0].mean()


def test_real_day_has_deficit_and_surplus(day):
    err = day.error_a
    assert err.max() > 1.0 and err.min() < -1.0
    hour = day.time_s / 3600
    assert np.all(err[(hour < 4) | (hour > 22)] > 0)  # night: deficit (Mode 2)
    assert np.any(err[(hour > 10) & (hour < 16)] < 0)  # midday: surplus (Mode 3)


def test_real_day_deterministic_and_fast(day):
    import time

    t0 = time.perf_counter()
    again = real_day()
    assert time.perf_counter() - t0 < 0.5
    np.testing.assert_array_equal(again.knots_s, day.knots_s)
    np.testing.assert_array_equal(again.demand_knots_a, day.demand_knots_a)
    np.testing.assert_array_equal(again.res_knots_a, day.res_knots_a)


def test_real_day_options():
    p = real_day(dt_s=60.0, duration_s=3 * 86400, day_of_year=364, house_type="MFH")
    assert p.knots_s[-1] == 3 * 86400 and p.time_s.shape == (3 * 1440,)
    # day_of_year is honoured: at 6:00 and 19:00 local standard time the sun is up in
    # Greensboro on 21 June (day 172) and down on 30 December (sunrise ~7:25, sunset ~17:15).
    june = real_day(dt_s=60.0)
    for minute in (6 * 60, 19 * 60):
        assert np.all(june.res_available_a[minute, :2] > 0.1)  # A
        assert np.all(p.res_available_a[minute, :2] == 0.0)
    same = real_day(pv_azimuth_deg=180.0, pv_max_a=(4.0, 4.0, 4.0), dt_s=60.0)
    assert same.res_names == ("pv1", "pv2", "pv3", "wind")
    np.testing.assert_array_equal(same.res_knots_a[:, 0], same.res_knots_a[:, 2])
    # The PV model is linear in the rating, I = I_max clip(POA / 1000 W/m2, 0, 1): a 10 A unit
    # at the same orientation gives 10 / 4 of the current, at every knot.
    rated_10 = real_day(pv_azimuth_deg=180.0, pv_max_a=(10.0,), dt_s=60.0)
    np.testing.assert_allclose(rated_10.res_knots_a[:, 0], 2.5 * same.res_knots_a[:, 0], atol=1e-9)
    assert rated_10.res_knots_a[:, 0].max() > 4.0  # so the rating really is what scales it
    short = real_day(dt_s=1e-3, duration_s=3.0)
    assert short.time_s.shape == (3000,)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"day_of_year": 0}, "day_of_year"),
        ({"day_of_year": 366}, "day_of_year"),
        ({"dt_s": 0.0}, "dt_s"),
        ({"duration_s": -1.0}, "duration_s"),
        ({"duration_s": 400 * 86400.0}, "duration_s"),
        ({"demand_peak_a": float("nan")}, "demand_peak_a"),
        ({"pv_max_a": (10.0, -1.0)}, "pv_max_a[1]"),
        ({"pv_azimuth_deg": (150.0, 180.0, 210.0)}, "pv_azimuth_deg"),
        ({"house_type": "castle"}, "house_type"),
        ({"wind_curve_ms": (3.0, 2.0, 25.0)}, "wind_curve_ms"),
    ],
)
def test_real_day_bad_arguments(kwargs, name):
    with pytest.raises(ConfigError, match=name.replace("[", r"\[").replace("]", r"\]")):
        real_day(**kwargs)


def test_wind_power_curve():
    v = np.array([0.0, 2.9, 3.0, 7.5, 12.0, 20.0, 24.9, 25.0, 30.0])
    f = wind_power_fraction(v)
    # At 7.5 m/s: (421.875 - 27) / (1728 - 27) = 394.875 / 1701 of rated power.
    np.testing.assert_allclose(f, [0, 0, 0, 0.2321428571, 1, 1, 1, 0, 0], atol=1e-9)


# ------------------------------------------------------------------- sampling / evaluation


def test_at_is_linear_interpolation_of_the_knots(day):
    # np.interp per column is an independent implementation of the same piecewise-linear law.
    t = np.random.default_rng(4).uniform(day.knots_s[0], day.knots_s[-1], 500)
    d, r = day.at(t)
    np.testing.assert_allclose(d, np.interp(t, day.knots_s, day.demand_knots_a), atol=1e-9)
    for j in range(day.n_res):
        np.testing.assert_allclose(
            r[:, j], np.interp(t, day.knots_s, day.res_knots_a[:, j]), atol=1e-9
        )  # 1 nA
    # at the knots the knot values come back exactly
    d3, r3 = day.at(day.knots_s)
    np.testing.assert_array_equal(d3, day.demand_knots_a)
    np.testing.assert_array_equal(r3, day.res_knots_a)
    # shapes follow t
    d4, r4 = day.at(np.zeros((2, 5)))
    assert d4.shape == (2, 5) and r4.shape == (2, 5, 3)


def test_sample_grid_and_limits():
    p = small_profile()
    t, d, r = p.sample(900.0)
    np.testing.assert_array_equal(t, 900.0 * np.arange(8))
    np.testing.assert_allclose(d, 1.0 + t / 3600.0)
    # t = 5400 s, halfway between the knots (5, 2) A and (10, 0.5) A of (pv1, wind).
    np.testing.assert_allclose(r[6], [7.5, 1.25])
    t, _, _ = p.sample(1.0, 10.0, start_s=3600.0)
    np.testing.assert_array_equal(t, 3600.0 + np.arange(10))
    with pytest.raises(ConfigError, match="duration_s"):
        p.sample(1.0, 7201.0)
    with pytest.raises(ConfigError, match="dt_s"):
        p.sample(-1.0)
    with pytest.raises(ConfigError, match=r"t: .*outside"):
        p.at(np.array([0.0, 7200.5]))
    with pytest.raises(ConfigError, match=r"t: "):
        p.at(float("nan"))
    big = small_profile(dt_s=7200.0 * 2 / MAX_SAMPLES)
    with pytest.raises(ConfigError, match=r"at\(t\)"):
        big.sample()


knot_values = st.floats(0.0, 50.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(
    steps=st.lists(st.floats(1e-3, 1e4), min_size=1, max_size=8),
    data=st.data(),
)
def test_interpolation_stays_within_knot_range(steps, data):
    knots = np.concatenate([[0.0], np.cumsum(steps)])
    k = knots.size
    demand = np.array(data.draw(st.lists(knot_values, min_size=k, max_size=k)))
    res = np.array(data.draw(st.lists(st.floats(0.0, 5.0), min_size=k, max_size=k)))[:, None]
    p = DayProfiles(knots, demand, res, ("wind",), np.array([5.0]))
    frac = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=20)))
    t = knots[0] + frac * (knots[-1] - knots[0])
    d, r = p.at(t)
    # Linear interpolation (np.interp, independent of the code's search) to 1 nA, and never
    # outside the knots' range, not even by rounding (the RES bound is a rating).
    np.testing.assert_allclose(d, np.interp(t, knots, demand), atol=1e-9)
    np.testing.assert_allclose(r[:, 0], np.interp(t, knots, res[:, 0]), atol=1e-9)
    assert np.all((d >= demand.min()) & (d <= demand.max()))
    assert np.all((r >= res.min()) & (r <= res.max()))


# ---------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("overrides", "pattern"),
    [
        (
            {"demand_knots_a": np.array([1.0, np.nan, 3.0])},
            r"profiles\.demand_a: NaN at t=3600 s; profiles must be finite and >= 0",
        ),
        ({"demand_knots_a": np.array([1.0, 2.0, -3.0])}, r"profiles\.demand_a: -3 at t=7200"),
        ({"demand_knots_a": np.array([1.0, 2.0])}, r"profiles\.demand_a: shape"),
        ({"res_knots_a": np.array([[0.0, 1.0], [np.inf, 2.0], [1, 1]])}, r"profiles\.pv1"),
        ({"res_knots_a": np.array([[0.0, 1.0], [5.0, 6.0], [1, 1]])}, r"profiles\.wind: 6 A"),
        ({"res_knots_a": np.ones((3, 3))}, r"profiles\.res_available_a: shape"),
        ({"res_max_a": np.array([10.0])}, r"profiles\.res_max_a: shape"),
        ({"res_max_a": np.array([10.0, 0.0])}, r"profiles\.res_max_a\[wind\]"),
        ({"res_names": ("a", "a")}, r"profiles\.res_names"),
        ({"knots_s": np.array([0.0, 3600.0, 3600.0])}, r"profiles\.time_s: not strictly"),
        ({"dt_s": 0.0}, r"dt_s"),
        ({"duration_s": 1e6}, r"duration_s"),
    ],
)
def test_validate_rejects(overrides, pattern):
    with pytest.raises(ConfigError, match=pattern):
        small_profile(**overrides)


def test_validate_accepts_and_is_readonly():
    p = small_profile()
    p.validate()
    with pytest.raises(ValueError):
        p.res_knots_a[0, 0] = 1.0
    assert p.span_s == 7200.0 and p.n_res == 2


# ----------------------------------------------------------------------------- synthetic


def test_synthetic_day_shapes_ranges_modes():
    p = synthetic_day()
    assert p.res_names == ("pv1", "pv2", "wind")
    assert p.res_available_a.shape == (86400, 3)
    assert abs(p.demand_a.max() - 20.0) < 1e-9
    hour = p.time_s / 3600
    pv = p.res_available_a[:, :2]
    assert np.all(pv[(hour < 5.5) | (hour > 20.5)] == 0)
    assert np.all(pv[(hour > 11) & (hour < 14)] > 5)
    err = p.error_a
    assert err.max() > 5 and err.min() < -5
    assert np.all(err[hour < 4] > 0) and np.all(err[(hour > 11) & (hour < 14)] < 0)
    am, pm = (hour > 7) & (hour < 8), (hour > 11) & (hour < 12)
    assert p.demand_a[am].mean() > p.demand_a[pm].mean() + 3  # morning peak


def test_synthetic_day_seeded():
    a, b, c = synthetic_day(seed=1), synthetic_day(seed=1), synthetic_day(seed=2)
    np.testing.assert_array_equal(a.res_knots_a, b.res_knots_a)
    np.testing.assert_array_equal(a.demand_knots_a, b.demand_knots_a)
    assert not np.array_equal(a.res_knots_a, c.res_knots_a)
    assert not np.array_equal(a.demand_knots_a, c.demand_knots_a)


def test_synthetic_day_bad_arguments():
    with pytest.raises(ConfigError, match="demand_peak_a"):
        synthetic_day(demand_base_a=10.0, demand_peak_a=5.0)
    with pytest.raises(ConfigError, match="cloudiness"):
        synthetic_day(cloudiness=1.0)
    with pytest.raises(ConfigError, match="seed"):
        synthetic_day(seed=1.5)
    with pytest.raises(ConfigError, match="wind_max_a"):
        synthetic_day(wind_max_a=0.0)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_surplus_day_always_surplus(seed):
    p = surplus_day(seed=seed, dt_s=10.0)
    assert np.all(p.error_a < 0)
    # The wind alone covers the demand (>= 80 % of its 5 A rating against a 3 A peak).
    assert np.all(p.res_available_a[:, 2] >= p.demand_a)


# ----------------------------------------------------------------------------------- CSV


def test_csv_round_trip(tmp_path, day):
    path = save_profile_csv(day, tmp_path / "day.csv")
    back = load_profile_csv(path, res_max_a={"pv1": 10.0, "pv2": 10.0, "wind": 5.0})
    assert back.res_names == day.res_names
    np.testing.assert_array_equal(back.knots_s, day.knots_s)
    np.testing.assert_array_equal(back.demand_knots_a, day.demand_knots_a)
    np.testing.assert_array_equal(back.res_knots_a, day.res_knots_a)
    seq = load_profile_csv(path, res_max_a=[10.0, 10.0, 5.0], dt_s=60.0)
    assert seq.res_names == ("pv1", "pv2", "wind") and seq.time_s.shape == (1440,)
    only_wind = load_profile_csv(path, res_max_a={"wind": 5.0})
    assert only_wind.res_names == ("wind",)


def write(tmp_path, text: str):
    path = tmp_path / "p.csv"
    path.write_text(text)
    return path


GOOD = "time_s,demand_a,pv1,wind\n0,1,0,1\n60,2,3,1\n120,3,4,2\n"


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        (GOOD.replace("60,2,3,1", "60,nan,3,1"), r"profiles\.demand_a: NaN at t=60 s"),
        (GOOD.replace("60,2,3,1", "60,2,-3,1"), r"profiles\.pv1: -3 at t=60 s"),
        (GOOD.replace("120,3,4,2", "120,3,4,9"), r"profiles\.wind: 9 A at t=120 s exceeds"),
        (GOOD.replace("120,3,4,2", "30,3,4,2"), r"profiles\.time_s: not strictly increasing"),
        (GOOD.replace("demand_a", "load"), r"missing column 'demand_a'"),
        (GOOD.replace("time_s", "t"), r"missing column 'time_s'"),
        (GOOD.replace(",wind", ",gust"), r"missing column 'wind'"),
        (GOOD.replace("60,2,3,1", "60,2,,1"), r"column 'pv1' row 3"),
        ("", r"empty"),
    ],
)
def test_bad_csv(tmp_path, text, pattern):
    with pytest.raises(ConfigError, match=pattern):
        load_profile_csv(write(tmp_path, text), res_max_a={"pv1": 10.0, "wind": 5.0})


def test_csv_missing_file_and_rating_count(tmp_path):
    with pytest.raises(ConfigError, match="path: .*not found"):
        load_profile_csv(tmp_path / "nope.csv", res_max_a=[1.0])
    with pytest.raises(ConfigError, match="res_max_a"):
        load_profile_csv(write(tmp_path, GOOD), res_max_a=[10.0])
    p = load_profile_csv(write(tmp_path, GOOD), res_max_a=[10.0, 5.0])
    assert p.res_names == ("pv1", "wind") and p.time_s.shape == (120,)
