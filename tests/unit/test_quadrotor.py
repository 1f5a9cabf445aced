"""The quadrotor plant (issue 20): the rigid body's physics, the low-level loop's step response
against the velocity lag (6.3) the NMPC predicts with, and the plant under every model."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.controllers.low_level import CascadedVelocityLoop, LowLevelGains
from mascot.models.dynamics import DoubleIntegrator, SingleIntegrator, VelocityLag
from mascot.models.quadrotor import GRAVITY, Quadrotor, QuadrotorParams
from mascot.runtime.plant import CommandDelay, ModelPlant
from mascot.runtime.quadrotor import QuadrotorPlant

CF = QuadrotorParams()
BODY = Quadrotor(CF)
DT = 1.0 / 120.0


def hover(n=1, z=5.0):
    p = np.zeros((n, 3))
    p[:, 2] = z
    return BODY.hover_state(p)


def test_the_crazyflie_hovers_at_the_thrust_that_is_its_weight():
    """Table 6.1: T_max = 1.9 m g, so the hover action a_0 = 2 / 1.9 - 1 holds it still for
    10 s (zero moments, zero rates): no drift beyond round-off."""
    x = hover()
    assert 0.5 * (CF.hover_action + 1) * CF.max_thrust_n == pytest.approx(CF.mass_kg * GRAVITY)
    a = np.array([[CF.hover_action, 0.0, 0.0, 0.0]])
    for _ in range(1200):
        x = BODY.step_array(x, a, np.zeros((1, 3)), DT)
    assert np.abs(x - hover()).max() < 1e-9


def test_with_no_thrust_it_falls_at_g():
    """a_0 = -1 is zero thrust: after 1 s, v_z = -g t and z = z0 - g t^2 / 2 (RK4 is exact on
    the quadratic), attitude untouched."""
    x = hover()
    a = np.array([[-1.0, 0.0, 0.0, 0.0]])
    for _ in range(120):
        x = BODY.step_array(x, a, np.zeros((1, 3)), DT)
    assert x[0, 5] == pytest.approx(-GRAVITY, abs=1e-9)
    assert x[0, 2] == pytest.approx(5.0 - 0.5 * GRAVITY, abs=1e-9)
    assert np.abs(x[0, 6:] - [1, 0, 0, 0, 0, 0, 0]).max() < 1e-12


def test_full_thrust_lifts_at_the_thrust_to_weight_ratio():
    x = BODY.step_array(hover(), np.array([[1.0, 0, 0, 0]]), np.zeros((1, 3)), DT)
    assert x[0, 5] / DT == pytest.approx((CF.thrust_to_weight - 1) * GRAVITY, rel=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4), st.integers(1, 240))
def test_the_attitude_stays_a_unit_quaternion(action, steps):
    """Whatever the action (moments at their limits included), |q| = 1 within 1e-9 after
    every step: R(q) stays orthonormal."""
    x = hover()
    a = np.array([action])
    for _ in range(steps):
        x = BODY.step_array(x, a, np.zeros((1, 3)), DT)
        assert abs(np.linalg.norm(x[0, 6:10]) - 1.0) < 1e-9


def test_a_torque_free_tumble_keeps_its_energy_and_angular_momentum():
    """Euler's equations without moments conserve the rotational energy and |J omega|: over
    1 s of an asymmetric tumble at 120 Hz, RK4 keeps both within 1e-9 relative."""
    x = hover()
    x[0, 10:13] = [3.0, -2.0, 5.0]
    j = np.array(CF.inertia_kgm2)

    def invariants(x):
        w = x[0, 10:13]
        return 0.5 * np.sum(j * w * w), np.linalg.norm(j * w)

    e0, h0 = invariants(x)
    zero_thrust = np.array([[-1.0, 0, 0, 0]])
    for _ in range(120):
        x = BODY.step_array(x, zero_thrust, np.zeros((1, 3)), DT)
    e1, h1 = invariants(x)
    assert abs(e1 / e0 - 1) < 1e-9 and abs(h1 / h0 - 1) < 1e-9


@pytest.mark.parametrize(
    "step", [(1.0, 0, 0), (0.2, 0, 0), (0, 0, 1.0), (0, 0, -0.5), (0.7, 0.7, 0)]
)
def test_the_velocity_loop_answers_a_step_on_the_scale_of_the_lag_tau(step):
    """Sec. 6.2: the NMPC's lag model (6.3) has tau = 0.3 s (Table 6.2): it reaches 63 % of a
    step at 0.3 s and stays within 5 % from 3 tau = 0.9 s. The cascaded loop on the rigid body
    reaches 63 % within [0.25, 0.45] s (the attitude loop adds its lag), stays within 5 %
    from 1.5 s at the latest, overshoots by at most 10 %, and never tilts past the 15 deg
    clamp of Sec. 6.6.2."""
    x0 = np.array([[0.0, 0.0, 5.0, 0.0, 0.0, 0.0]])
    plant = QuadrotorPlant(VelocityLag(ts=DT, tau=0.3), x0, ts=DT)
    s = np.array(step)
    mag = np.linalg.norm(s)
    t = (np.arange(480) + 1) * DT
    along, tilt = [], []
    for _ in t:
        plant.actuate(s[None])
        along.append(plant.velocities[0] @ s / mag)
        q = plant.body_state[0, 6:10]
        tilt.append(math.degrees(math.acos(1 - 2 * (q[1] ** 2 + q[2] ** 2))))
    along = np.array(along)
    t63 = t[np.argmax(along >= 0.632 * mag)]
    outside = np.abs(along - mag) > 0.05 * mag
    settled = t[np.flatnonzero(outside).max() + 1]
    assert 0.25 <= t63 <= 0.45
    assert settled <= 1.5
    assert along.max() <= 1.10 * mag
    assert max(tilt) <= 15.0


def test_the_compiled_step_is_the_component_code_on_numpy():
    """The plant's CasADi function (one control step of 12 ticks, mapped over the drones) is
    the same component code run on NumPy arrays, to round-off; for velocity and for
    acceleration commands."""
    rng = np.random.default_rng(3)
    for model in (VelocityLag(ts=0.1, tau=0.3), DoubleIntegrator(ts=0.1)):
        x0 = np.column_stack([rng.normal(size=(4, 3)), np.zeros((4, 3))])
        plant = QuadrotorPlant(model, x0, ts=0.1)
        x, integral = tuple(plant.body_state.T), tuple(plant.integral.T)
        gusts = [(np.zeros(4),) * 3] * plant.substeps
        for _ in range(20):
            u = rng.normal(scale=0.8, size=(4, 3))
            plant.actuate(u)
            x, integral = plant.step_numpy(x, integral, tuple(u.T), gusts)
            assert np.abs(np.stack(x, axis=1) - plant.body_state).max() < 1e-9


def test_the_drones_of_a_swarm_do_not_couple():
    """One plant of 6 drones flies each exactly as a plant of that drone alone."""
    rng = np.random.default_rng(0)
    model = VelocityLag(ts=0.1, tau=0.3)
    x0 = np.column_stack([rng.normal(size=(6, 3)) * 5, np.zeros((6, 3))])
    u = rng.normal(scale=0.7, size=(30, 6, 3))
    swarm = QuadrotorPlant(model, x0, ts=0.1)
    alone = [QuadrotorPlant(model, x0[i : i + 1], ts=0.1) for i in range(6)]
    for k in range(30):
        swarm.actuate(u[k])
        for i, p in enumerate(alone):
            p.actuate(u[k, i : i + 1])
    assert np.abs(swarm.state - np.vstack([p.state for p in alone])).max() < 1e-12


@pytest.mark.parametrize(
    "model",
    [SingleIntegrator(ts=0.1), VelocityLag(ts=0.1, tau=0.3), DoubleIntegrator(ts=0.1)],
    ids=["single", "lag", "double"],
)
def test_the_plant_reports_states_in_the_models_coordinates(model):
    x0 = model.from_motion(np.array([[1.0, 2.0, 5.0]]), np.zeros((1, 3)))
    plant = QuadrotorPlant(model, x0, ts=0.1)
    for _ in range(40):
        plant.actuate(
            np.array([[0.3, -0.2, 0.1]]) if model.command == "velocity" else np.zeros((1, 3))
        )
    assert plant.state.shape == x0.shape
    np.testing.assert_array_equal(model.position(plant.state), plant.positions)
    if model.n_x == 6:
        np.testing.assert_array_equal(plant.state[:, 3:], plant.velocities)


def test_acceleration_commands_ramp_the_velocity_as_the_double_integrator_does():
    """Ch. 7 commands accelerations: 0.5 m/s^2 along x for 2 s brings the drone to about
    1 m/s, as (7.1) does, within the loop's lag (0.1 m/s)."""
    model = DoubleIntegrator(ts=0.01)
    x0 = np.array([[0.0, 0.0, 5.0, 0.0, 0.0, 0.0]])
    plant = QuadrotorPlant(model, x0, ts=0.01)
    for _ in range(200):
        plant.actuate(np.array([[0.5, 0.0, 0.0]]))
    assert plant.substeps == 2  # 200 Hz: at least the 120 Hz asked for
    assert plant.velocities[0, 0] == pytest.approx(1.0, abs=0.1)


def test_gusts_are_seeded_and_have_the_stated_spread():
    """Off by default (two runs equal); on, a run repeats with its seed, another seed differs,
    and the force's spread over 50 drones x 60 s is the stated standard deviation within
    10 % (about 4,500 independent samples at a 1 s correlation time)."""
    model = VelocityLag(ts=0.1, tau=0.3)
    x0 = np.column_stack([np.zeros((50, 2)), np.full(50, 5.0), np.zeros((50, 3))])

    def forces(seed, std):
        plant = QuadrotorPlant(model, x0, ts=0.1, gust_std_n=std, seed=seed)
        return np.concatenate([plant._gusts() for _ in range(600)], axis=1)

    assert not forces(0, 0.0).any()
    a, b, c = forces(1, 0.02), forces(1, 0.02), forces(2, 0.02)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.std() == pytest.approx(0.02, rel=0.1)


def test_a_delayed_command_is_applied_one_step_late():
    model = SingleIntegrator(ts=0.1)
    x0 = np.zeros((2, 3))
    late, now = CommandDelay(ModelPlant(model, x0)), ModelPlant(model, x0)
    u = np.random.default_rng(0).normal(size=(5, 2, 3))
    late.actuate(u[0])
    np.testing.assert_array_equal(late.state, x0)  # zero input over the first step
    for k in range(1, 5):
        late.actuate(u[k])
        now.actuate(u[k - 1])
        np.testing.assert_array_equal(late.state, now.state)


def test_the_loops_action_is_bounded_and_each_drones_own():
    """The loop on NumPy arrays for 3 drones equals itself on each drone alone (no coupling
    through its integrators) and its action stays within [-1, 1]^4."""
    loop = CascadedVelocityLoop(CF, LowLevelGains())
    rng = np.random.default_rng(5)
    x = hover(3)
    x[:, 3:6] = rng.normal(size=(3, 3))
    v_sp, a_ff = rng.normal(size=(3, 3)) * 3, np.zeros((3, 3))
    action, integral = loop(tuple(x.T), (np.zeros(3),) * 3, tuple(v_sp.T), tuple(a_ff.T), DT)
    action = np.stack(action, 1)
    assert np.abs(action).max() <= 1.0
    for i in range(3):
        one, _ = loop(
            tuple(x[i : i + 1].T),
            (np.zeros(1),) * 3,
            tuple(v_sp[i : i + 1].T),
            (np.zeros(1),) * 3,
            DT,
        )
        np.testing.assert_array_equal(np.stack(one, 1)[0], action[i])


def test_the_sensors_noise_has_its_spread_and_the_link_is_read_where_the_drone_is():
    """sensors.*: each step's draw is fixed by (seed, step); over 2,000 drones the position and
    velocity errors have the stated standard deviations within 5 % (2 x 6,000 samples); the
    bandwidth is the field at the true position."""
    from mascot.swarm.sensing import BandwidthSensors

    rng = np.random.default_rng(0)
    p = rng.uniform(0, 50, size=(2000, 3))
    plant = ModelPlant(SingleIntegrator(ts=0.1), p)
    field = lambda x, y: x + 10 * y  # noqa: E731
    sense = BandwidthSensors(field, position_noise_m=0.5, velocity_noise_mps=0.1, seed=7)
    first, again, later = sense(3, 0.3, plant), sense(3, 0.3, plant), sense(4, 0.4, plant)
    pos = np.array([m.position for m in first])
    vel = np.array([m.velocity for m in first])
    np.testing.assert_array_equal(pos, [m.position for m in again])
    assert not np.array_equal(pos, [m.position for m in later])
    assert (pos - p).std() == pytest.approx(0.5, rel=0.05)
    assert vel.std() == pytest.approx(0.1, rel=0.05)
    np.testing.assert_array_equal([m.bandwidth for m in first], field(p[:, 0], p[:, 1]))
