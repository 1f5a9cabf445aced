"""Models, camera footprint, bandwidth map (4.19) and paths."""

import casadi as ca
import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import quad

from mascot.environment.bandwidth import BandwidthField, reference_altitude
from mascot.models.camera import footprint_polygons, half_side, swept_footprints
from mascot.models.dynamics import DoubleIntegrator, SingleIntegrator, VelocityLag
from mascot.planners.paths import road_path, semicircle_path, sine_path

finite = st.floats(-100, 100, allow_nan=False)


@settings(max_examples=50, deadline=None)
@given(st.lists(finite, min_size=6, max_size=6), st.floats(0.01, 1.0))
def test_single_integrator_numpy_and_casadi_agree_on_hypothesis_draws(values, ts):
    model = SingleIntegrator(ts)
    s, u = np.array(values[:3]), np.array(values[3:])
    sym_s, sym_u = ca.SX.sym("s", 3), ca.SX.sym("u", 3)
    f = ca.Function("f", [sym_s, sym_u], [model.step_casadi(sym_s, sym_u)])
    assert_allclose(np.asarray(f(s, u)).ravel(), model.step(s, u), atol=1e-12)


def test_single_integrator_is_eq_4_1():
    assert_allclose(SingleIntegrator(0.1).step([1.0, 2.0, 3.0], [1.0, -1.0, 0.5]), [1.1, 1.9, 3.05])


def test_double_integrator_is_exact_for_a_held_acceleration():
    """(7.1) under a constant u for 1 s in 100 steps lands where p0 + v0 t + u t^2 / 2 says."""
    model = DoubleIntegrator(0.01)
    x = np.array([[1.0, -2.0, 6.0, 0.5, 0.0, -0.1]])
    u = np.array([[0.2, -0.4, 0.05]])
    for _ in range(100):
        x = model.step(x, u)
    p0, v0 = np.array([1.0, -2.0, 6.0]), np.array([0.5, 0.0, -0.1])
    assert_allclose(x[0, :3], p0 + v0 + 0.5 * u[0], atol=1e-12)
    assert_allclose(x[0, 3:], v0 + u[0], atol=1e-12)


def test_footprint_side_is_eq_4_8():
    # phi = 90 deg: L = 2 z tan(45 deg) = 2 z, so R = z.
    assert_allclose(half_side(7.0, aperture_deg=90.0), 7.0)
    # phi = 60 deg: R = z tan(30 deg) = 10 / sqrt(3) = 5.7735 m (a missing /2 would give 17.3 m).
    assert_allclose(half_side(10.0, aperture_deg=60.0), 5.7735027, atol=1e-6)  # 1 um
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
    # Bilinear at a cell centre is the mean of its four corners; halfway along a cell side the
    # mean of its two ends (values[iy, ix]: y picks the row).
    v = f1.values
    assert_allclose(f1(np.array([12.5]), np.array([12.5])), v[:2, :2].mean())
    assert_allclose(f1(np.array([25.0]), np.array([62.5])), (v[2, 1] + v[3, 1]) / 2)
    assert_allclose(f1(np.array([37.5]), np.array([50.0])), (v[2, 1] + v[2, 2]) / 2)
    nearest = BandwidthField(v, 0, 0, 25.0, "nearest")
    # (37, 62) m is 1.48 cells in x, 2.48 in y: node (ix, iy) = (1, 2); (38, 62) m rounds to (2, 2).
    assert_allclose(nearest(np.array([37.0, 38.0]), np.array([62.0, 62.0])), [v[2, 1], v[2, 2]])


def test_paths_are_parametrised_by_arc_length():
    # (path, start, end, point at a quarter of the length), m, from the shapes' geometry.
    paths = [
        # The crest y = 50 + 20 m at x = 20 + 120 / 4 m is a quarter of the way by symmetry.
        (
            sine_path(x_start=20, x_end=140, y_center=50, amplitude=20, periods=1),
            [20, 50],
            [140, 50],
            [50, 70],
        ),
        # Upper half circle, left to right: at a quarter, 45 deg up from the left end.
        (
            semicircle_path(center_x=80, center_y=20, radius=45),
            [35, 20],
            [125, 20],
            [80 - 45 / np.sqrt(2), 20 + 45 / np.sqrt(2)],
        ),
        (
            road_path(
                waypoints=np.array([[20, 25], [70, 25], [70, 75], [140, 75]]), corner_radius=15
            ),
            [20, 25],
            [140, 75],
            None,
        ),
    ]
    assert_allclose(paths[1][0].length, np.pi * 45, atol=1e-3)  # 1 mm
    for p, start, end, quarter in paths:
        s = np.linspace(0, p.length, 3001)
        step = np.linalg.norm(np.diff(p.point(s), axis=0), axis=1)
        # Equal arc-length steps give equal chords (to 1 mm on 5 cm steps) at this curvature.
        assert_allclose(step, s[1] - s[0], atol=1e-3)
        assert_allclose(p.point(0.0), start, atol=1e-9)
        assert_allclose(p.point(p.length), end, atol=1e-9)
        assert_allclose(p.point(p.length + 10), end, atol=1e-9)  # clipped
        if quarter is not None:
            assert_allclose(p.point(p.length / 4), quarter, atol=1e-3)  # 1 mm


def test_road_corners_are_tangent_continuous():
    p = road_path(waypoints=np.array([[0, 0], [50, 0], [50, 50]]), corner_radius=15)
    s = np.linspace(0.5, p.length - 0.5, 500)
    headings = np.array([p.heading(x) for x in s])
    turn = np.degrees(np.arccos(np.clip(np.sum(headings[1:] * headings[:-1], axis=1), -1, 1)))
    assert turn.max() < 2.0  # no kink: at most 2 degrees between 0.25 m apart samples
    # Two 35 m legs and the quadratic Bezier (35, 0) -> (50, 0) -> (50, 15), whose length is
    # the integral of |B'(t)| = |2 (1 - t) (15, 0) + 2 t (0, 15)| over [0, 1] (24.3484 m).
    bezier, _ = quad(lambda t: 30 * np.hypot(1 - t, t), 0.0, 1.0, epsabs=1e-12)
    assert_allclose(p.length, 70 + bezier, atol=1e-3)  # 1 mm


def test_twin_conformance_check_accepts_both_twins_and_rejects_a_sign_error():
    from mascot.testing import check_casadi_twin

    rng = np.random.default_rng(1)
    check_casadi_twin(SingleIntegrator(0.1), rng=rng)
    check_casadi_twin(DoubleIntegrator(0.01), rng=rng)

    class SignError(SingleIntegrator):
        def step_casadi(self, x, u):
            return x - self.ts * u

    with pytest.raises(AssertionError, match="differ"):
        check_casadi_twin(SignError(0.1), rng=rng)


@settings(max_examples=30, deadline=None)
@given(st.lists(finite, min_size=3, max_size=3), st.integers(1, 12), st.floats(0.01, 1.0))
def test_single_integrator_rollout_is_the_step_repeated(x0, steps, ts):
    model = SingleIntegrator(ts)
    u = np.random.default_rng(steps).uniform(-1.0, 1.0, (steps, 3))
    x, expected = np.array(x0), []
    for k in range(steps):
        x = model.step(x, u[k])
        expected.append(x)
    # round-off of a sum of at most 12 terms of |ts u| <= 1 m on positions up to 100 m
    assert_allclose(model.rollout(np.array(x0), u), expected, rtol=0, atol=1e-12)


def test_velocity_lag_is_rk4_of_6_3_close_to_the_exact_solution():
    """(6.3) is linear: for a held u, v(t) = u + (v0 - u) e^{-t/tau} and
    p(t) = p0 + u t + tau (v0 - u)(1 - e^{-t/tau}). One RK4 step of Ts = 0.1 s with tau = 0.3 s
    (Table 6.2) has a local error of order (Ts/tau)^5 / 120 ~ 3e-5 relative."""
    from scipy.linalg import expm

    model = VelocityLag(0.1, 0.3)
    x0 = np.array([1.0, -2.0, 3.0, 0.4, -0.2, 0.0])
    u = np.array([1.0, 0.5, -0.3])
    x, t = x0.copy(), 0.0
    for _ in range(50):  # 5 s: the velocity has settled on the command
        x = model.step(x, u)
        t += 0.1
    v0, p0, tau = x0[3:], x0[:3], 0.3
    decay = np.exp(-t / tau)
    exact = np.concatenate([p0 + u * t + tau * (v0 - u) * (1 - decay), u + (v0 - u) * decay])
    assert_allclose(x, exact, atol=1e-4)  # m and m/s: the RK4 error accumulated over 50 steps
    # the exact discretisation, as a cross-check of the closed form above
    a = np.zeros((6, 6))
    a[:3, 3:] = np.eye(3)
    a[3:, 3:] = -np.eye(3) / tau
    b = np.vstack([np.zeros((3, 3)), np.eye(3) / tau])
    m = expm(np.block([[a, b], [np.zeros((3, 9))]]) * t)
    assert_allclose(m[:6, :6] @ x0 + m[:6, 6:] @ u, exact, atol=1e-12)


def test_velocity_lag_twin_agrees():
    from mascot.testing import check_casadi_twin

    check_casadi_twin(VelocityLag(0.1, 0.3), rng=np.random.default_rng(3))


def test_hotspot_field_is_eq_6_6():
    from mascot.environment.bandwidth import HotspotField

    field = HotspotField(500.0, np.array([[0.0, 0.0], [100.0, 0.0]]), np.array([4000.0, 2000.0]),
                         np.array([10.0, 20.0]))  # fmt: skip
    # at the first centre: base + its peak + the second one's tail at 100 m (exp(-12.5))
    assert field(0.0, 0.0) == pytest.approx(500 + 4000 + 2000 * np.exp(-(100**2) / 800))
    # one sigma from the first centre; the second adds its tail at 100.5 m
    tail = 2000 * np.exp(-(100**2 + 10**2) / 800)
    assert field(0.0, 10.0) == pytest.approx(500 + 4000 * np.exp(-0.5) + tail, rel=1e-12)
    assert field(1e4, 1e4) == pytest.approx(500.0)
    grid = field.on_grid((0.0, -10.0, 100.0, 10.0), 5.0)
    assert grid.values.shape == (5, 21)
    assert grid(50.0, 0.0) == pytest.approx(field(50.0, 0.0))  # a node: exact


@settings(max_examples=50, deadline=None)
@given(st.floats(0, 50), st.floats(0, 50), st.floats(0, 2 * np.pi))
def test_one_hotspot_decreases_with_distance(r1, dr, angle):
    from mascot.environment.bandwidth import HotspotField

    field = HotspotField(100.0, np.array([[3.0, -2.0]]), np.array([900.0]), np.array([15.0]))
    ux, uy = np.cos(angle), np.sin(angle)
    near = field(3.0 + r1 * ux, -2.0 + r1 * uy)
    far = field(3.0 + (r1 + dr) * ux, -2.0 + (r1 + dr) * uy)
    assert 100.0 <= far <= near <= 1000.0
