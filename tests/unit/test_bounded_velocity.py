"""The theorem of Sec. 7.3: with (7.27), |v| < M for all t and the position converges.

The closed loop is integrated with RK4 at 10 ms, small against every time constant drawn here
(1/K_d >= 0.2 s, 1/omega >= 0.5 s)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.controllers.bounded_velocity import bounded_velocity_control, lyapunov

DT = 0.01


def closed_loop(x0, v0, xr, *, kp, kd, m, t_end):
    def f(x, v):
        return v, bounded_velocity_control(x, v, xr, kp=kp, kd=kd, m=m)

    x, v = float(x0), float(v0)
    xs, vs = [x], [v]
    for _ in range(int(t_end / DT)):
        k1 = f(x, v)
        k2 = f(x + DT / 2 * k1[0], v + DT / 2 * k1[1])
        k3 = f(x + DT / 2 * k2[0], v + DT / 2 * k2[1])
        k4 = f(x + DT * k3[0], v + DT * k3[1])
        x += DT / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v += DT / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        xs.append(x)
        vs.append(v)
    return np.array(xs), np.array(vs)


def test_control_is_finite_and_continuous_at_zero_velocity():
    m, kp = 1.5, 2.0
    u0 = bounded_velocity_control(3.0, 0.0, 1.0, kp=kp, kd=1.0, m=m)
    # The limit v / tan(pi v / 2M) -> 2M/pi gives u(v=0) = -(2M/pi)^2 K_p (c - c_r).
    assert u0 == pytest.approx(-((2 * m / np.pi) ** 2) * kp * 2.0, rel=1e-12)
    eps = bounded_velocity_control(3.0, np.array([1e-9, -1e-9]), 1.0, kp=kp, kd=1.0, m=m)
    assert np.all(np.abs(eps - u0) < 1e-8)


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
    # V never increases (7.35), up to RK4's local error.
    assert np.all(np.diff(vl) <= 1e-9 * (1 + vl[:-1]))
