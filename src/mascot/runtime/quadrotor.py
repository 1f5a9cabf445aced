"""A quadrotor plant under the agents (thesis Sec. 6.2, 6.6.1-6.6.2): every drone a rigid body
(`models.quadrotor`, the Crazyflie 2.x of Table 6.1) flown by the cascaded PI-PD velocity loop
(`controllers.low_level`), both at the plant's rate (120 Hz in the thesis). The agents do not
change: their NMPCs still predict with their own model, and what they command is what that
model takes:

- a velocity (the single integrator (4.1) of ch. 4/5, the velocity lag (6.1)-(6.4) of ch. 6):
  the loop's setpoint for the whole control step;
- an acceleration (the double integrator (7.1) of ch. 7): the setpoint ramps from the
  velocity at the start of the step, v(t_k) + a (t - t_k), with a as feed-forward.

`state` is the true motion in the agents' model coordinates (`from_motion`: what a trace
records), `positions` and `velocities` the rigid bodies' own. Optional gusts: a force per axis,
a first-order Gauss-Markov process of standard deviation `gust_std_n` and correlation time
`gust_time_s`, discretised exactly at the plant's rate and seeded by the run's seed.

Speed: the loop and the physics of one control step (all its ticks) are traced once into a
CasADi function of one drone and mapped over the swarm, so a control step is one call with no
Python loop over ticks or drones (12 ticks of N = 8 drones: about 0.1 ms, against 6 ms for the
same component code on NumPy arrays, which `step_numpy` keeps as the reference the tests
compare it with).
"""

from __future__ import annotations

import math

import numpy as np

from mascot.controllers.low_level import CascadedVelocityLoop, LowLevelGains
from mascot.models.ops import NUMPY, casadi_ops
from mascot.models.quadrotor import Quadrotor, QuadrotorParams
from mascot.runtime.plant import Dynamics

__all__ = ["QuadrotorPlant"]

CRAZYFLIE = QuadrotorParams()  # Table 6.1
THESIS_GAINS = LowLevelGains()  # Sec. 6.6.2 (tilt, attitude bandwidth) and tau = 0.3 s


class QuadrotorPlant:
    """N quadrotors starting level at x0's positions and velocities; `substeps` ticks of the
    low-level loop and the physics per control step `ts`: ceil(rate_hz ts), so the loop runs
    at rate_hz or a little faster (120 Hz at ts = 0.1 s, 200 Hz at ch. 7's 0.01 s)."""

    def __init__(
        self,
        model: Dynamics,
        x0: np.ndarray,
        *,
        ts: float,
        rate_hz: float = 120.0,
        params: QuadrotorParams = CRAZYFLIE,
        gains: LowLevelGains = THESIS_GAINS,
        gust_std_n: float = 0.0,
        gust_time_s: float = 1.0,
        seed: int = 0,
    ) -> None:
        self.model = model
        self.n_u = model.n_u
        self.x0 = np.array(x0, dtype=float)
        if self.x0.ndim != 2 or self.x0.shape[1] != model.n_x:
            raise ValueError(f"initial states must be (N, {model.n_x}), not {self.x0.shape}")
        # at least rate_hz, a whole number of ticks per control step (round-off kept out)
        self.substeps = max(1, math.ceil(ts * rate_hz - 1e-9))
        self.dt = ts / self.substeps
        self.body = Quadrotor(params)
        self.loop = CascadedVelocityLoop(params, gains)
        self.gust_std_n, self.gust_time_s, self.seed = gust_std_n, gust_time_s, seed
        self.acceleration = model.command == "acceleration"
        self._step = self._compiled_step(len(self.x0))
        self.reset()

    def step_numpy(self, x, integral, u, gusts):
        """One control step in component form: rigid-body states x (13 components),
        integrals (3), commands u (3), gusts (substeps, 3) of components, N; `xp` NumPy."""
        return self._control_step(x, integral, u, gusts, NUMPY)

    def _control_step(self, x, integral, u, gusts, xp):
        v_start = x[3:6]
        a_ff = u if self.acceleration else (0.0, 0.0, 0.0)
        for j in range(self.substeps):
            if self.acceleration:  # the setpoint ramps over the step
                v_sp = tuple(v_start[i] + u[i] * (j * self.dt) for i in range(3))
            else:
                v_sp = u
            action, integral = self.loop(x, integral, v_sp, a_ff, self.dt, xp)
            x = self.body.step(x, action, gusts[j], self.dt, xp)
        return x, integral

    def _compiled_step(self, n: int):
        import casadi as ca

        x, integral = ca.SX.sym("x", 13), ca.SX.sym("i", 3)
        u, g = ca.SX.sym("u", 3), ca.SX.sym("g", 3 * self.substeps)
        gusts = [tuple(g[3 * j + i] for i in range(3)) for j in range(self.substeps)]
        xs, ints = self._control_step(
            tuple(x[i] for i in range(13)),
            tuple(integral[i] for i in range(3)),
            tuple(u[i] for i in range(3)),
            gusts,
            casadi_ops(),
        )
        f = ca.Function("quadrotor_step", [x, integral, u, g], [ca.vertcat(*xs), ca.vertcat(*ints)])
        return f.map(n)

    def reset(self) -> None:
        p0 = self.model.position(self.x0)
        v0 = self.model.velocity(self.x0, np.zeros((len(self.x0), self.n_u)))
        self.body_state = self.body.hover_state(p0, v0)
        self.integral = np.zeros((len(self.x0), 3))
        self._rng = np.random.default_rng(self.seed)
        self._gust = np.zeros((len(self.x0), 3))
        self.state = self.model.from_motion(self.positions, self.velocities)

    def _gusts(self) -> np.ndarray:
        """(N, substeps, 3) N: the gust force at each tick of the next control step."""
        n = len(self.x0)
        out = np.zeros((n, self.substeps, 3))
        if self.gust_std_n == 0.0:
            return out
        phi = math.exp(-self.dt / self.gust_time_s)
        noise = self._rng.standard_normal((self.substeps, n, 3))
        for j in range(self.substeps):
            self._gust = phi * self._gust + self.gust_std_n * math.sqrt(1.0 - phi * phi) * noise[j]
            out[:, j] = self._gust
        return out

    def actuate(self, commands: np.ndarray) -> np.ndarray:
        u = np.asarray(commands, dtype=float)
        n = len(self.x0)
        x, integral = self._step(
            self.body_state.T, self.integral.T, u.T, self._gusts().reshape(n, -1).T
        )
        self.body_state = np.asarray(x).T
        self.integral = np.asarray(integral).T
        self.state = self.model.from_motion(self.positions, self.velocities)
        return self.state

    @property
    def positions(self) -> np.ndarray:
        return self.body_state[:, :3]

    @property
    def velocities(self) -> np.ndarray:
        return self.body_state[:, 3:6]
