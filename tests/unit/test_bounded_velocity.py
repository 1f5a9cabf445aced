"""The theorem of Sec. 7.3: with (7.27), |v| < M for all t and the position converges.

The closed loop is integrated with an adaptive 8th-order Runge-Kutta (DOP853, rtol 1e-11), so
the integration error stays far below the 1e-9 relative tolerance of the Lyapunov check even
when a large initial error makes the first accelerations hundreds of m/s^2 (time scales of a
few ms: a fixed 10 ms step is not small enough there)."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from mascot.controllers.bounded_velocity import bounded_velocity_control, lyapunov

SAMPLE_S = 0.01  # where the trajectory is checked


def closed_loop(x0, v0, xr, *, kp, kd, m, t_end):
    def f(_t, y):
        return [y[1], bounded_velocity_control(y[0], y[1], xr, kp=kp, kd=kd, m=m)]

    t = np.arange(0.0, t_end, SAMPLE_S)
    sol = solve_ivp(f, (0.0, t[-1]), [x0, v0], method="DOP853", t_eval=t, rtol=1e-11, atol=1e-12)
    assert sol.success, sol.message
    return sol.y[0], sol.y[1]


def test_control_is_finite_and_continuous_at_zero_velocity():
    m, kp = 1.5, 2.0
    u0 = bounded_velocity_control(3.0, 0.0, 1.0, kp=kp, kd=1.0, m=m)
    # The limit v / tan(pi v / 2M) -> 2M/pi gives u(v=0) = -(2M/pi)^2 K_p (c - c_r).
    assert u0 == pytest.approx(-((2 * m / np.pi) ** 2) * kp * 2.0, rel=1e-12)
    eps = bounded_velocity_control(3.0, np.array([1e-9, -1e-9]), 1.0, kp=kp, kd=1.0, m=m)
    assert np.all(np.abs(eps - u0) < 1e-8)


def test_control_is_eq_7_27_at_a_generic_velocity():
    # M = 1 m/s, v = 0.5 m/s: pi v / 2M = pi/4, so sin = cos = 1/sqrt(2), tan = 1 and
    # u = -K_d (2/pi) (1/2) - (2/pi) K_p (1/2) (0.5 / 1) (c - c_r)
    #   = -(K_d + K_p (c - c_r) / 2) / pi.
    kp, kd, error = 3.0, 2.0, 4.0
    u = bounded_velocity_control(5.0, 0.5, 5.0 - error, kp=kp, kd=kd, m=1.0)
    assert u == pytest.approx(-(kd + kp * error / 2) / np.pi, abs=1e-12)  # -8/pi m/s^2
    # The same point with the velocity reversed: the damping term flips, the other does not.
    u = bounded_velocity_control(5.0, -0.5, 5.0 - error, kp=kp, kd=kd, m=1.0)
    assert u == pytest.approx((kd - kp * error / 2) / np.pi, abs=1e-12)


def test_control_vanishes_at_the_velocity_bound():
    u = bounded_velocity_control(0.0, np.array([1.0, -1.0, 1.2]), 5.0, kp=3.0, kd=2.0, m=1.0)
    assert np.all(np.isfinite(u)) and np.all(np.abs(u) < 1e-9)


@settings(max_examples=20, deadline=None)
@given(
    kp=st.floats(1.0, 10.0),
    kd=st.floats(0.5, 5.0),
    m=st.floats(0.5, 3.0),
    x0=st.floats(-10.0, 10.0),
    v_frac=st.floats(-0.95, 0.95),
    xr=st.floats(-10.0, 10.0),
)
@example(kp=9.0, kd=1.0, m=3.0, x0=0.0, v_frac=0.0, xr=10.0)  # ~330 m/s^2 at the start
def test_theorem_bounded_velocity_and_convergence(kp, kd, m, x0, v_frac, xr):
    # Slowest pole of the linearisation s^2 + K_d s + (2M/pi)^2 K_p sets the time to converge.
    omega2 = (2 * m / np.pi) ** 2 * kp
    slowest = min(-np.roots([1.0, kd, omega2]).real)
    t_end = 2 * abs(x0 - xr) / m + 10.0 / slowest
    x, v = closed_loop(x0, v_frac * m, xr, kp=kp, kd=kd, m=m, t_end=t_end)
    assert np.all(np.abs(v) < m)
    assert abs(x[-1] - xr) <= 1e-3 * (1 + abs(x0 - xr))  # e^-10 of the initial error, and 1 mm
    assert abs(v[-1]) <= 1e-3 * m
    vl = lyapunov(x, v, xr, kp=kp, m=m)
    # V never increases (7.35), up to the integrator's error (DOP853, rtol 1e-11).
    assert np.all(np.diff(vl) <= 1e-9 * (1 + vl[:-1]))


@settings(max_examples=20, deadline=None)
@given(st.floats(0.05, 0.6), st.floats(1.0, 9.0), st.floats(1.0, 9.0))
@example(0.5625, 1.0, 5.0)  # slow loop: a fixed horizon was too short (found by hypothesis)
def test_a_moving_reference_is_trailed_by_the_predicted_lag(frac, kp, kd):
    """pursuit_lag: a ramp reference at speed v < M is tracked at speed v, trailing by
    (K_d / K_p) tan^2(pi v / 2M) / v once the transient has died out."""
    from mascot.controllers.bounded_velocity import pursuit_lag

    m = 1.0
    v = frac * m
    lag = pursuit_lag(v, kp=kp, kd=kd, m=m)

    def f(t, y):
        return [y[1], bounded_velocity_control(y[0], y[1], v * t, kp=kp, kd=kd, m=m)]

    # 40 time constants of the error dynamics linearised at the steady state (e = -lag, v)
    h = 1e-6
    du_de = (
        bounded_velocity_control(-lag + h, v, 0.0, kp=kp, kd=kd, m=m)
        - bounded_velocity_control(-lag - h, v, 0.0, kp=kp, kd=kd, m=m)
    ) / (2 * h)
    du_dv = (
        bounded_velocity_control(-lag, v + h, 0.0, kp=kp, kd=kd, m=m)
        - bounded_velocity_control(-lag, v - h, 0.0, kp=kp, kd=kd, m=m)
    ) / (2 * h)
    slowest = np.abs(np.linalg.eigvals([[0.0, 1.0], [du_de, du_dv]]).real).min()
    t_end = 40.0 / slowest
    sol = solve_ivp(f, (0, t_end), [0.0, 0.0], method="DOP853", rtol=1e-10, atol=1e-12)
    x, vel = sol.y[:, -1]
    assert vel == pytest.approx(v, rel=1e-4)
    assert v * t_end - x == pytest.approx(lag, rel=1e-3)


finite = st.floats(-1e3, 1e3, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(finite, min_size=3, max_size=3),
    st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3),
    st.lists(finite, min_size=3, max_size=3),
    st.floats(0.1, 10.0),
    st.floats(0.1, 10.0),
    st.floats(0.2, 3.0),
)
def test_the_one_agent_form_gives_the_bits_of_the_array_form(c, v, c_ref, kp, kd, m):
    """The grid agents call the compiled one-agent form; the vectorised baseline and every
    analysis the array form: the same law must give the same bits (one closed loop)."""
    from mascot.controllers.bounded_velocity import bounded_velocity_control_3

    c, v, c_ref = (np.array(a, dtype=float) for a in (c, v, c_ref))
    ours = bounded_velocity_control_3(c, v, c_ref, kp, kd, m)
    array_form = bounded_velocity_control(c, v, c_ref, kp=kp, kd=kd, m=m)
    assert ours.tobytes() == array_form.tobytes()
