"""A rigid-body quadrotor, vectorised over a swarm: the Crazyflie 2.x of thesis Sec. 6.6.1
(Table 6.1) under a normalised wrench action, as the thesis' simulator takes it (Sec. 6.6.2).

State per drone, x (13,): position p (3) m, velocity v (3) m/s (world frame, z up), attitude
as a unit quaternion q = (w, x, y, z) (body to world), body rates omega (3) rad/s. Dynamics:

    p' = v,   m v' = T R(q) e3 - m g e3 + F,   q' = q * (0, omega) / 2,
    J omega' = M - omega x J omega

with T the collective thrust along the body z axis, M the body moments, F an external force
(a gust). The action a in [-1, 1]^4 maps to T = (a_0 + 1) / 2 * T_max, T_max = (T/W) m g, and
M = (a_1, a_2, a_3) M_s: the thrust and moment limits are the action's bounds. One `step` is a
fourth-order Runge-Kutta step with the action and force held, the quaternion renormalised after
it (so R(q) stays orthonormal to round-off). Neither drag nor the ground is modelled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mascot.models.ops import NUMPY

__all__ = ["GRAVITY", "Quadrotor", "QuadrotorParams"]

GRAVITY = 9.81  # m/s^2


@dataclass(frozen=True)
class QuadrotorParams:
    """Table 6.1: mass kg, inertia (Jxx, Jyy, Jzz) kg m^2, thrust-to-weight ratio, moment scale
    M_s N m (the body moment at a moment action of 1)."""

    mass_kg: float = 0.028
    inertia_kgm2: tuple[float, float, float] = (1.4e-5, 1.4e-5, 2.17e-5)
    thrust_to_weight: float = 1.9
    moment_scale_nm: float = 2e-4

    @property
    def max_thrust_n(self) -> float:
        return self.thrust_to_weight * self.mass_kg * GRAVITY

    @property
    def hover_action(self) -> float:
        """The thrust action a_0 whose thrust is the weight."""
        return 2.0 / self.thrust_to_weight - 1.0


class Quadrotor:
    """The rigid-body dynamics of drones with one set of `QuadrotorParams`, in component form:
    a state is a sequence of 13 components (each an array over the drones, or a CasADi
    symbol), so the same code runs on NumPy (`step_array`) and is traced by CasADi
    (`runtime.quadrotor`); `xp` is `models.ops.NUMPY` or `casadi_ops()`."""

    n_x = 13

    def __init__(self, params: QuadrotorParams) -> None:
        self.params = params

    def hover_state(self, p: np.ndarray, v: np.ndarray | None = None) -> np.ndarray:
        """(N, 13): at positions p (N, 3) with velocities v (default at rest), level, no rates."""
        p = np.asarray(p, dtype=float)
        x = np.zeros((len(p), self.n_x))
        x[:, :3] = p
        if v is not None:
            x[:, 3:6] = v
        x[:, 6] = 1.0
        return x

    def wrench(self, action, xp=NUMPY):
        """Thrust N and body moments (3) N m of an action (4 components), clipped to [-1, 1]."""
        a = [xp.fmin(xp.fmax(c, -1.0), 1.0) for c in action]
        thrust = 0.5 * (a[0] + 1.0) * self.params.max_thrust_n
        ms = self.params.moment_scale_nm
        return thrust, (a[1] * ms, a[2] * ms, a[3] * ms)

    def derivative(self, x, thrust, moments, force):
        """x' (13 components) under thrust, moments (3) and an external force (3), N."""
        _, _, _, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = x
        m = self.params.mass_kg
        jx, jy, jz = self.params.inertia_kgm2
        t = thrust / m
        # m v' = T R(q) e3 - m g e3 + F; R(q) e3 is the body z axis in the world frame
        ax = 2 * (qx * qz + qw * qy) * t + force[0] / m
        ay = 2 * (qy * qz - qw * qx) * t + force[1] / m
        az = (1 - 2 * (qx * qx + qy * qy)) * t + force[2] / m - GRAVITY
        # q' = q * (0, omega) / 2 (body rates)
        dqw = -0.5 * (qx * wx + qy * wy + qz * wz)
        dqx = 0.5 * (qw * wx + qy * wz - qz * wy)
        dqy = 0.5 * (qw * wy - qx * wz + qz * wx)
        dqz = 0.5 * (qw * wz + qx * wy - qy * wx)
        # Euler's equations, J omega' = M - omega x J omega (J diagonal)
        dwx = (moments[0] - (jz - jy) * wy * wz) / jx
        dwy = (moments[1] - (jx - jz) * wz * wx) / jy
        dwz = (moments[2] - (jy - jx) * wx * wy) / jz
        return (vx, vy, vz, ax, ay, az, dqw, dqx, dqy, dqz, dwx, dwy, dwz)

    def step(self, x, action, force, dt: float, xp=NUMPY):
        """x (13 components) after dt s under the action (4) and force (3), held (RK4); the
        quaternion renormalised."""
        thrust, moments = self.wrench(action, xp)

        def f(x):
            return self.derivative(x, thrust, moments, force)

        def add(x, k, h):
            return [a + h * b for a, b in zip(x, k, strict=True)]

        k1 = f(x)
        k2 = f(add(x, k1, 0.5 * dt))
        k3 = f(add(x, k2, 0.5 * dt))
        k4 = f(add(x, k3, dt))
        out = [
            a + dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=True)
        ]
        norm = xp.sqrt(out[6] * out[6] + out[7] * out[7] + out[8] * out[8] + out[9] * out[9])
        return (*out[:6], *(c / norm for c in out[6:10]), *out[10:])

    def step_array(
        self, x: np.ndarray, action: np.ndarray, force: np.ndarray, dt: float
    ) -> np.ndarray:
        """`step` on arrays: states (N, 13), actions (N, 4), forces (N, 3) N."""
        return np.stack(self.step(tuple(x.T), tuple(action.T), tuple(force.T), dt), axis=1)
