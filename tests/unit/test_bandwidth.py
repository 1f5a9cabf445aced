"""The swarm bandwidth profiles, `bandwidth.kind`: uniform random (Sec. 4.6), the diagonal and
horizontal steps of Sec. 5.6.3 (Cases 1, 2) and Gaussian hotspots (Eq. (6.6)), in kbit/s."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from mascot.environment.bandwidth import BandwidthField, HotspotField, SampledField, StepField
from mascot.errors import ConfigError
from mascot.run.scenarios import parse_scenario
from mascot.scenarios.loading import scenario_to_toml
from mascot.swarm.world import build_field

B_MIN, B_MAX = 500.0, 5000.0
BOUNDS = (0.0, 0.0, 160.0, 100.0)  # the default area


def scenario(strategy: str = "predefined_path", seed: int = 0, **bandwidth):
    return parse_scenario(
        {"kind": "swarm", "strategy": strategy, "seed": seed, "bandwidth": bandwidth}
    )


def field(**bandwidth):
    return build_field(scenario(**bandwidth))


# ------------------------------------------------------------------------------- uniform


@pytest.mark.parametrize("strategy", ["predefined_path", "grid"])
def test_uniform_is_the_default_and_draws_the_same_numbers_as_before(strategy):
    f = build_field(scenario(strategy, seed=7))
    assert isinstance(f, BandwidthField) and f.interpolation == "linear"
    # What build_field drew before the profiles existed: one uniform draw per node, row-major
    # (ny, nx), nodes 25 m apart from (0, 0) covering 160 x 100 m.
    want = np.random.default_rng(7).uniform(B_MIN, B_MAX, size=(5, 8))
    np.testing.assert_array_equal(f.values, want)
    assert (f.x0, f.y0, f.cell_m) == (0.0, 0.0, 25.0)


def test_uniform_numbers_for_seed_0_are_pinned():
    # Regression values of the seed-0 field (the ch. 4/7 goldens fly over such fields).
    f = field()
    assert_allclose(f.values[0, :3], [3366.3276, 1714.0402, 684.3809], atol=1e-4)
    assert_allclose(f.values[4, 7], 2110.0784, atol=1e-4)
    assert_allclose(f(np.array([12.5]), np.array([12.5])), f.values[:2, :2].mean())


def test_uniform_reads_cell_and_interpolation():
    f = field(cell_m=10.0, interpolation="nearest")
    assert f.values.shape == (11, 17) and f.interpolation == "nearest"


# ------------------------------------------------------------------------------- steps


def test_diagonal_is_high_upper_left_and_low_lower_right_case_1():
    f = field(kind="diagonal")
    assert isinstance(f, SampledField) and isinstance(f.function, StepField)
    # upper-left corner region, lower-right corner region
    assert_allclose(f(np.array([5.0, 20.0, 0.0]), np.array([95.0, 80.0, 100.0])), B_MAX)
    assert_allclose(f(np.array([155.0, 140.0, 160.0]), np.array([5.0, 20.0, 0.0])), B_MIN)
    # Either side of the diagonal y = 100/160 x through the centre (80, 50), abruptly; on it
    # the mean of the two levels.
    assert f(80.0, 50.01) == B_MAX and f(80.0, 49.99) == B_MIN
    assert f(80.0, 50.0) == (B_MIN + B_MAX) / 2
    # beyond the area the half-planes continue
    assert f(-50.0, 300.0) == B_MAX and f(400.0, -20.0) == B_MIN


def test_diagonal_follows_the_bounding_box_of_the_area():
    bounds = (10.0, 20.0, 50.0, 120.0)
    f = StepField.diagonal(bounds, low=1.0, high=2.0)
    # the diagonal passes through both corners and the centre (30, 70)
    assert f(10.0, 20.0) == f(50.0, 120.0) == f(30.0, 70.0) == 1.5
    assert f(11.0, 119.0) == 2.0 and f(49.0, 21.0) == 1.0


def test_horizontal_is_high_above_mid_height_case_2():
    f = field(kind="horizontal")
    x = np.array([-30.0, 0.0, 80.0, 160.0, 500.0])
    assert_allclose(f(x, np.full_like(x, 50.5)), B_MAX)
    assert_allclose(f(x, np.full_like(x, 49.5)), B_MIN)
    assert_allclose(f(x, np.full_like(x, 50.0)), (B_MIN + B_MAX) / 2)
    assert f(80.0, 99.0) == B_MAX and f(80.0, 1.0) == B_MIN
    # The mid-height of the bounding box, wherever it lies.
    g = StepField.horizontal((0.0, 40.0, 10.0, 60.0), low=1.0, high=3.0)
    assert g(5.0, 50.1) == 3.0 and g(5.0, 49.9) == 1.0


def test_transition_is_a_linear_ramp_centred_on_the_boundary():
    f = field(kind="horizontal", transition_m=10.0)
    y = np.array([40.0, 45.0, 47.5, 50.0, 52.5, 55.0, 60.0])
    span = B_MAX - B_MIN
    want = B_MIN + span * np.array([0.0, 0.0, 0.25, 0.5, 0.75, 1.0, 1.0])
    assert_allclose(f(np.full_like(y, 80.0), y), want)
    # Diagonal: the ramp runs along the normal to the diagonal, so at a signed distance d m
    # t = 1/2 + d / 10.
    g = field(kind="diagonal", transition_m=10.0)
    n = np.array([-100.0, 160.0]) / np.hypot(160.0, 100.0)  # unit normal to the high side
    for d in (-6.0, -2.5, 0.0, 2.5, 6.0):
        x, y = np.array([80.0, 50.0]) + d * n
        assert g(x, y) == pytest.approx(B_MIN + span * np.clip(0.5 + d / 10.0, 0, 1))


@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.5, 50.0),
    st.floats(-500, 500),
    st.floats(-500, 500),
    st.floats(-500, 500),
    st.floats(-500, 500),
)
def test_a_ramp_changes_no_faster_than_its_slope(w, x1, y1, x2, y2):
    f = StepField.diagonal(BOUNDS, low=B_MIN, high=B_MAX, transition_m=w)
    lipschitz = (B_MAX - B_MIN) / w  # kbit/s per m
    assert abs(f(x1, y1) - f(x2, y2)) <= lipschitz * np.hypot(x2 - x1, y2 - y1) + 1e-6


def test_step_field_rejects_a_bad_normal_or_transition():
    with pytest.raises(ValueError, match="normal"):
        StepField(1.0, 2.0, (0.0, 0.0), (1.0, 1.0))
    with pytest.raises(ValueError, match="transition_m"):
        StepField(1.0, 2.0, (0.0, 0.0), (0.0, 1.0), -1.0)


# ------------------------------------------------------------------------------- bounds

POINT = st.floats(-1e4, 1e4)


@settings(max_examples=200, deadline=None)
@given(
    st.sampled_from(["uniform", "diagonal", "horizontal"]),
    st.integers(0, 2**32 - 1),
    st.floats(1.0, 4000.0),
    st.floats(1.0, 4000.0),
    st.floats(0.0, 80.0),
    st.sampled_from(["linear", "nearest"]),
    st.lists(st.tuples(POINT, POINT), min_size=1, max_size=20),
)
def test_every_value_lies_in_min_max_inside_and_outside_the_area(
    kind, seed, b_min, spread, transition, interpolation, points
):
    b_max = b_min + spread
    f = field(
        kind=kind,
        seed=seed,
        min_kbps=b_min,
        max_kbps=b_max,
        transition_m=transition,
        interpolation=interpolation,
    )
    x, y = np.array(points).T
    b = f(x, y)
    assert b.shape == x.shape
    assert np.all((b >= b_min) & (b <= b_max)), (b.min(), b.max())
    assert f.values.min() >= b_min and f.values.max() <= b_max


# ------------------------------------------------------------------------------- hotspots


def test_hotspots_default_peaks_near_max_at_the_first_centre_eq_6_6():
    f = field(kind="hotspots")
    assert isinstance(f, SampledField) and isinstance(f.function, HotspotField)
    # at a centre: base (min_kbps) + its peak + the other's tail
    tail2 = 3000.0 * np.exp(-((40 - 120) ** 2 + (65 - 30) ** 2) / (2 * 20.0**2))
    assert f(40.0, 65.0) == pytest.approx(B_MIN + 4500.0 + tail2, rel=1e-12)
    assert f(40.0, 65.0) == pytest.approx(B_MAX, abs=1.0)
    tail1 = 4500.0 * np.exp(-((40 - 120) ** 2 + (65 - 30) ** 2) / (2 * 25.0**2))
    assert f(120.0, 30.0) == pytest.approx(B_MIN + 3000.0 + tail1, rel=1e-12)
    # far from both: the base
    assert f(1e4, -1e4) == pytest.approx(B_MIN)
    # everywhere at least the base; at most base + the peaks
    x, y = np.meshgrid(np.linspace(-50, 210, 53), np.linspace(-50, 150, 41))
    b = f(x, y)
    assert b.shape == x.shape and b.min() >= B_MIN and b.max() <= B_MIN + 7500.0


def test_hotspots_from_the_scenario_and_none_at_all():
    spots = [{"x_m": 10.0, "y_m": 20.0, "peak_kbps": 1000.0, "sigma_m": 5.0}]
    f = field(kind="hotspots", min_kbps=200.0, max_kbps=1500.0, hotspots=spots)
    assert f(10.0, 20.0) == pytest.approx(1200.0)
    assert f(15.0, 20.0) == pytest.approx(200.0 + 1000.0 * np.exp(-0.5))
    flat = field(kind="hotspots", hotspots=[])
    assert_allclose(flat(np.array([0.0, 80.0]), np.array([0.0, 50.0])), B_MIN)
    assert_allclose(flat.values, B_MIN)


# ------------------------------------------------------------------------------- interface


@pytest.mark.parametrize("kind", ["diagonal", "horizontal", "hotspots"])
def test_exact_kinds_sample_their_function_on_the_plot_nodes(kind):
    f = field(kind=kind, cell_m=20.0)
    assert f.values.shape == (6, 9) and (f.x0, f.y0, f.cell_m) == (0.0, 0.0, 20.0)
    gx, gy = np.meshgrid(20.0 * np.arange(9), 20.0 * np.arange(6))
    np.testing.assert_array_equal(f.values, f.function(gx, gy))
    # __call__ is the function, not an interpolation of the samples
    x, y = np.array([13.0, 77.7]), np.array([41.0, 52.2])
    np.testing.assert_array_equal(f(x, y), f.function(x, y))


@pytest.mark.parametrize("kind", ["uniform", "diagonal", "horizontal", "hotspots"])
def test_every_kind_evaluates_any_common_shape(kind):
    f = field(kind=kind)
    assert np.shape(f(np.float64(3.0), np.float64(4.0))) == ()
    x = np.linspace(0, 160, 12).reshape(3, 4)
    assert f(x, x / 2).shape == (3, 4)
    assert f(x[:, :, None], np.ones((1, 1, 5))).shape == (3, 4, 5)  # broadcast
    assert f.values.shape == (5, 8)


def test_the_grid_strategy_dispatches_the_same_way():
    a = build_field(scenario("grid", kind="diagonal"))
    b = field(kind="diagonal")
    np.testing.assert_array_equal(a.values, b.values)


def test_keys_of_other_kinds_are_accepted_and_the_resolved_file_rebuilds_the_field():
    sc = scenario(kind="horizontal", interpolation="nearest", transition_m=4.0, cell_m=5.0)
    again = parse_scenario(tomllib.loads(scenario_to_toml(sc)))
    assert again.bandwidth == sc.bandwidth
    np.testing.assert_array_equal(build_field(again).values, build_field(sc).values)
    assert len(again.bandwidth.hotspots) == 2  # the defaults, written out


@pytest.mark.parametrize(
    ("bandwidth", "words"),
    [
        ({"kind": "foo"}, ("bandwidth.kind", "'uniform', 'diagonal', 'horizontal' or 'hotspots'")),
        ({"transition_m": -1.0}, ("bandwidth.transition_m",)),
        ({"hotspots": [{"x_m": 0, "y_m": 0, "peak_kbps": 1, "sigma_m": 0}]}, ("sigma_m",)),
        ({"hotspots": [{"x_m": 0, "y_m": 0, "peak": 1, "sigma_m": 1}]}, ("peak_kbps", "peak")),
    ],
)
def test_bad_bandwidth_keys_are_named(bandwidth, words):
    with pytest.raises(ConfigError) as err:
        scenario(**bandwidth)
    for word in words:
        assert word in str(err.value)
