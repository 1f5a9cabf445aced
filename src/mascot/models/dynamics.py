"""Agent dynamics as objects: a NumPy step for the plant and its CasADi twin for prediction.

The NMPC of an agent predicts with `step_casadi` of the same object whose `step` the plant
(`runtime.plant.ModelPlant`) integrates, so `mascot.testing.check_casadi_twin` on a model tests the
code that runs on both sides. States and inputs are `(..., n_x)` and `(..., n_u)` arrays (any
leading agent or time axes); SI units. `command` says what an input is ("velocity" or
"acceleration"), and `from_motion` the state of a body moving as another plant says (a
quadrotor's position and velocity), so a plant that is not the model can take the same inputs
and report states in the same coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

__all__ = ["DoubleIntegrator", "SingleIntegrator", "VelocityLag"]


@dataclass(frozen=True)
class SingleIntegrator:
    """Discrete 3D single integrator, Eq. (4.1): s(k+1) = s(k) + Ts u(k).

    x = s = (x, y, z) m; u = velocity (m/s) held over the sample; ts s.
    """

    ts: float
    n_x: int = 3
    n_u: int = 3
    command: ClassVar[str] = "velocity"

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.asarray(x, dtype=float) + self.ts * np.asarray(u, dtype=float)

    def step_casadi(self, x, u):
        return x + self.ts * u

    def position(self, x: np.ndarray) -> np.ndarray:
        return x

    def velocity(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The velocity over the last sample is the input held over it."""
        return u

    def from_motion(self, p: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The state of a body at positions p (..., 3) moving at v: its position."""
        return np.array(p, dtype=float)

    def rollout(self, x0: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """States x(1..K) (K, 3) from x0 under the inputs (K, 3): `step` applied K times, in
        closed form (x0 + Ts * cumulative sum), equal to the loop up to round-off."""
        return np.asarray(x0, dtype=float) + self.ts * np.cumsum(inputs, axis=0)


@dataclass(frozen=True)
class DoubleIntegrator:
    """3D double integrator (7.1), p' = v, v' = u, integrated exactly for the zero-order-held
    acceleration over ts: p(k+1) = p + v ts + u ts^2 / 2, v(k+1) = v + u ts.

    x = (p, v): position m (3) then velocity m/s (3); u = acceleration m/s^2 (3); ts s.
    """

    ts: float
    n_x: int = 6
    n_u: int = 3
    command: ClassVar[str] = "acceleration"

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
        p, v, ts = x[..., :3], x[..., 3:], self.ts
        return np.concatenate([p + v * ts + 0.5 * ts * ts * u, v + u * ts], axis=-1)

    def step_casadi(self, x, u):
        import casadi as ca

        p, v, ts = x[:3], x[3:], self.ts
        return ca.vertcat(p + v * ts + 0.5 * ts * ts * u, v + u * ts)

    def position(self, x: np.ndarray) -> np.ndarray:
        return x[..., :3]

    def velocity(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return x[..., 3:]

    def from_motion(self, p: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The state (p, v) of a body at positions p (..., 3) moving at v (..., 3)."""
        return np.concatenate([p, v], axis=-1)


@dataclass(frozen=True)
class VelocityLag:
    """The ch. 6 quadrotor model (6.1)-(6.4): x = (p, v), u = velocity command, a first-order
    lag of the low-level velocity loop, v' = (u - v) / tau, p' = v, discretised by one
    fourth-order Runge-Kutta step of ts (6.4), as the thesis does.

    x = position m (3) then velocity m/s (3); u = velocity command m/s (3); ts s; tau s.
    """

    ts: float
    tau: float
    n_x: int = 6
    n_u: int = 3
    command: ClassVar[str] = "velocity"

    def _rk4(self, x, u, f):
        h = self.ts
        k1 = f(x, u)
        k2 = f(x + 0.5 * h * k1, u)
        k3 = f(x + 0.5 * h * k2, u)
        k4 = f(x + h * k3, u)
        return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        def f(x, u):
            v = x[..., 3:]
            return np.concatenate([v, (u - v) / self.tau], axis=-1)

        return self._rk4(np.asarray(x, dtype=float), np.asarray(u, dtype=float), f)

    def step_casadi(self, x, u):
        import casadi as ca

        def f(x, u):
            v = x[3:]
            return ca.vertcat(v, (u - v) / self.tau)

        return self._rk4(x, u, f)

    def position(self, x: np.ndarray) -> np.ndarray:
        return x[..., :3]

    def velocity(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return x[..., 3:6]

    def from_motion(self, p: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The state (p, v) of a body at positions p (..., 3) moving at v (..., 3)."""
        return np.concatenate([p, v], axis=-1)
