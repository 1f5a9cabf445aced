"""Models, camera footprint, bandwidth map (4.19) and paths."""

import casadi as ca
import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from mascot.environment.bandwidth import BandwidthField, reference_altitude
from mascot.models.camera import footprint_polygons, half_side, swept_footprints
from mascot.models.uav import single_integrator_step, single_integrator_step_casadi
from mascot.planners.paths import road_path, semicircle_path, sine_path

finite = st.floats(-100, 100, allow_nan=False)


@settings(max_examples=50, deadline=None)
@given(st.lists(finite, min_size=6, max_size=6), st.floats(0.01, 1.0))
def test_single_integrator_numpy_and_casadi_agree_on_hypothesis_draws(values, ts):
    s, u = np.array(values[:3]), np.array(values[3:])
    sym_s, sym_u = ca.SX.sym("s", 3), ca.SX.sym("u", 3)
    f = ca.Function("f", [sym_s, sym_u], [single_integrator_step_casadi(sym_s, sym_u, ts=ts)])
    assert_allclose(np.asarray(f(s, u)).ravel(), single_integrator_step(s, u, ts=ts), atol=1e-12)


def test_single_integrator_is_eq_4_1():
    assert_allclose(
        single_integrator_step([1.0, 2.0, 3.0], [1.0, -1.0, 0.5], ts=0.1), [1.1, 1.9, 3.05]
    )


def test_footprint_side_is_eq_4_8():
    # phi = 90 deg: L = 2 z tan(45 deg) = 2 z, so R = z.
    assert_allclose(half_side(7.0, aperture_deg=90.0), 7.0)
    assert_allclose(2 * half_side(10.0, aperture_deg=60.0), 2 * 10.0 * np.tan(np.deg2rad(30.0)))
    sq = footprint_polygons(np.array([[5.0, 5.0, 4.0]]), aperture_deg=90.0)[0]
    assert_allclose(sq.bounds, (1.0, 1.0, 9.0, 9.0))


@settings(max_examples=30, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-20, 20), st.floats(-20, 20), st.floats(4, 10)), min_size=2, max_size=2
    ),
)
def test_swept_footprint_contains_every_intermediate_square(pair):
    """conv(A u B) is exactly the area swept by the linearly moving, scaling square."""
    a, b = np.array(pair)
    hull = swept_footprints(np.array([[a], [b]]), aperture_deg=90.0)[0, 0]
    for t in np.linspace(0, 1, 11):
        sq = footprint_polygons(((1 - t) * a + t * b)[None], aperture_deg=90.0)[0]
        assert hull.buffer(1e-9).contains(sq)
    union = shapely.union_all(footprint_polygons(np.linspace(a, b, 400), aperture_deg=90.0))
    # 400 intermediate squares fill the hull up to slivers of ~1/400 of the motion.
    assert union.area <= hull.area + 1e-9
    assert union.area >= hull.area * 0.99


@settings(max_examples=100, deadline=None)
@given(st.floats(-1e4, 2e4), st.floats(-1e4, 2e4))
def test_reference_altitude_is_saturated_monotone(b1, b2):
    kw = dict(b_min=500.0, b_max=5000.0, z_min=4.0, z_max=10.0)
    z1, z2 = reference_altitude(b1, **kw), reference_altitude(b2, **kw)
    assert 4.0 <= z1 <= 10.0
    if b1 <= b2:
        assert z1 <= z2 + 1e-12


def test_reference_altitude_end_points_eq_4_19():
    kw = dict(b_min=500.0, b_max=5000.0, z_min=4.0, z_max=10.0)
    assert_allclose(reference_altitude([0, 500, 2750, 5000, 9000], **kw), [4, 4, 7, 10, 10])


def test_bandwidth_field_is_seeded_uniform_and_continuous():
    bounds = (0.0, 0.0, 160.0, 100.0)
    kw = dict(cell_m=25.0, b_min=500.0, b_max=5000.0)
    f1 = BandwidthField.uniform_random(bounds, rng=np.random.default_rng(3), **kw)
    f2 = BandwidthField.uniform_random(bounds, rng=np.random.default_rng(3), **kw)
    assert_allclose(f1.values, f2.values)
    assert f1.values.min() >= 500 and f1.values.max() <= 5000
    # The grid covers the area.
    assert (f1.values.shape[1] - 1) * 25 >= 160 and (f1.values.shape[0] - 1) * 25 >= 100
    # Nodes are reproduced exactly; between nodes the linear field moves by less than the node
    # spread times the fraction of a cell travelled (Lipschitz bound of bilinear interpolation).
    assert_allclose(f1(np.array([25.0]), np.array([50.0])), f1.values[2, 1])
    x = np.linspace(0, 160, 2001)
    b = f1(x, np.full_like(x, 37.0))
    assert np.max(np.abs(np.diff(b))) <= 4500 * 2 * (x[1] - x[0]) / 25 + 1e-9
    nearest = BandwidthField(f1.values, 0, 0, 25.0, "nearest")
    assert set(np.unique(nearest(x, np.full_like(x, 37.0)))) <= set(f1.values.ravel())


def test_paths_are_parametrised_by_arc_length():
    paths = [
        sine_path(x_start=20, x_end=140, y_center=50, amplitude=20, periods=1),
        semicircle_path(center_x=80, center_y=20, radius=45),
        road_path(waypoints=np.array([[20, 25], [70, 25], [70, 75], [140, 75]]), corner_radius=15),
    ]
    assert_allclose(paths[1].length, np.pi * 45, rtol=1e-5)
    for p in paths:
        s = np.linspace(0, p.length, 3001)
        step = np.linalg.norm(np.diff(p.point(s), axis=0), axis=1)
        # Equal arc-length steps give equal chords (to 1 mm on 5 cm steps) at this curvature.
        assert_allclose(step, s[1] - s[0], atol=1e-3)
        assert_allclose(p.point(0.0), p.start)
        assert_allclose(p.point(p.length), p.end)
        assert_allclose(p.point(p.length + 10), p.end)  # clipped


def test_road_corners_are_tangent_continuous():
    p = road_path(waypoints=np.array([[0, 0], [50, 0], [50, 50]]), corner_radius=15)
    s = np.linspace(0.5, p.length - 0.5, 500)
    headings = np.array([p.heading(x) for x in s])
    turn = np.degrees(np.arccos(np.clip(np.sum(headings[1:] * headings[:-1], axis=1), -1, 1)))
    assert turn.max() < 2.0  # no kink: at most 2 degrees between 0.25 m apart samples
    # The bend replaces two 15 m legs by a curve longer than their chord 15 sqrt(2).
    assert 70 + 15 * np.sqrt(2) < p.length < 100


def test_single_integrator_twin_conformance():
    from mascot.testing import check_casadi_twin

    check_casadi_twin(
        single_integrator_step,
        single_integrator_step_casadi,
        (3, 3),
        rng=np.random.default_rng(1),
        ts=0.1,
    )
