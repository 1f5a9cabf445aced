"""The agents' commands on crazyflow's simulator (`plant.kind = "crazyflow"`, the extra
`mascot[crazyflow]`): a third-party physics engine (JAX; first-principles Crazyflie dynamics
under its own Mellinger state controller) behind the same `Plant` calls as
`runtime.quadrotor.QuadrotorPlant`.

The adapter feeds crazyflow's state command (position, velocity, acceleration, attitude, rates)
at its state-controller rate (100 Hz): the velocity command (or, for ch. 7's acceleration
commands, the velocity ramped from the step's start, with the acceleration as feed-forward)
and, as position setpoint, the drone's measured position at every tick. A position setpoint
left where the step began would pull the drone back (and, left to drift, saturate its
controller): pinned, the position error is zero and the loop tracks the velocity. The thesis'
mass and inertia (Table 6.1, or the scenario's `plant.mass_kg`, `plant.inertia_kgm2`) replace
crazyflow's Crazyflie model's (`DRONE`); its motors, thrust limits, drag and controller gains
are its own, and its controller's thrust feed-forward, which assumes the model's mass, is
corrected by a vertical acceleration feed-forward to the true weight.
"""

from __future__ import annotations

import math

import numpy as np

from mascot.models.quadrotor import GRAVITY, QuadrotorParams
from mascot.runtime.plant import Dynamics

__all__ = ["EXTRA_HINT", "CrazyflowPlant", "require_crazyflow"]

EXTRA_HINT = "crazyflow is not installed: pip install 'mascot[crazyflow]'"
STATE_HZ = 100  # crazyflow's state (position/velocity) controller
PHYSICS_HZ = 500  # its dynamics
# Of crazyflow's Crazyflie models, the one whose controller assumes the mass nearest Table 6.1's
# (29 g against 28 g; its thrust limit, 4 x 0.12 N, is T/W = 1.75 at 28 g against 1.9).
DRONE = "cf2x_L250"


def require_crazyflow() -> None:
    """ImportError saying how to install the extra, unless crazyflow can be imported."""
    try:
        import crazyflow  # noqa: F401
    except ImportError as exc:
        raise ImportError(EXTRA_HINT) from exc


class CrazyflowPlant:
    """N drones in one crazyflow world, starting level and at rest at x0's positions."""

    def __init__(
        self, model: Dynamics, x0: np.ndarray, *, ts: float, params: QuadrotorParams
    ) -> None:
        require_crazyflow()
        import jax.numpy as jnp
        from crazyflow.control import Control
        from crazyflow.control.core import load_params
        from crazyflow.sim import Sim

        self.model = model
        self.n_u = model.n_u
        self.x0 = np.array(x0, dtype=float)
        n = len(self.x0)
        self.ticks = round(ts * STATE_HZ)
        if self.ticks < 1 or not math.isclose(self.ticks, ts * STATE_HZ, rel_tol=1e-9):
            raise ValueError(
                f"simulation.ts_s: crazyflow's state controller runs at {STATE_HZ} Hz, so the "
                f"control period must be a whole number of its ticks (got {ts:g} s)"
            )
        self.dt = 1.0 / STATE_HZ
        self.acceleration = model.command == "acceleration"
        self.sim = Sim(n_worlds=1, n_drones=n, drone=DRONE, control=Control.state,
                       freq=PHYSICS_HZ, state_freq=STATE_HZ, device="cpu")  # fmt: skip
        # Its controller's thrust feed-forward is m_c (a_sp + g) with its own mass m_c; this
        # vertical feed-forward makes it the true weight at hover, m_c (a + g) = m g.
        core = load_params("mellinger", DRONE)["core"]
        m_c = float(core["mass"])
        self._weight_ff = GRAVITY * (params.mass_kg / m_c - 1.0)
        # Its rotors start still: spun up to hover (a quarter of the weight each, solving its
        # thrust polynomial c0 + c1 rpm + c2 rpm^2), the drones start hovering as ours do.
        c0, c1, c2 = (float(c) for c in core["rpm2thrust"])
        quarter = params.mass_kg * GRAVITY / 4.0
        self._hover_rpm = (-c1 + math.sqrt(c1 * c1 - 4.0 * c2 * (c0 - quarter))) / (2.0 * c2)
        j = jnp.diag(jnp.array(params.inertia_kgm2))
        for name in ("data", "default_data"):  # the reset copies default_data
            data = getattr(self.sim, name)
            p = data.params.replace(mass=jnp.full_like(data.params.mass, params.mass_kg),
                                    J=jnp.broadcast_to(j, data.params.J.shape),
                                    J_inv=jnp.broadcast_to(jnp.linalg.inv(j), data.params.J.shape))  # fmt: skip
            setattr(self.sim, name, data.replace(params=p))
        self._jnp = jnp
        self.reset()

    def reset(self) -> None:
        self.sim.reset()
        p0 = self.model.position(self.x0)
        v0 = self.model.velocity(self.x0, np.zeros((len(self.x0), self.n_u)))
        states = self.sim.data.states
        states = states.replace(
            pos=self._jnp.asarray(p0[None]),
            vel=self._jnp.asarray(v0[None]),
            rotor_vel=self._jnp.full_like(states.rotor_vel, self._hover_rpm),
        )
        self.sim.data = self.sim.data.replace(states=states)
        self._read()

    def _read(self) -> None:
        s = self.sim.data.states
        self._p = np.asarray(s.pos[0], dtype=float)
        self._v = np.asarray(s.vel[0], dtype=float)
        self.state = self.model.from_motion(self._p, self._v)

    def actuate(self, commands: np.ndarray) -> np.ndarray:
        u = np.asarray(commands, dtype=float)
        n = len(self.x0)
        cmd = np.zeros((1, n, 16))
        cmd[..., 12] = 1.0  # level, yaw 0 (crazyflow's quaternions are x, y, z, w)
        cmd[..., 8] = self._weight_ff
        v_start = self._v.copy()
        per_tick = PHYSICS_HZ // STATE_HZ
        for j in range(self.ticks):
            cmd[0, :, 0:3] = self._p  # pinned to the measured position
            if self.acceleration:
                cmd[0, :, 3:6] = v_start + u * (j * self.dt)
                cmd[0, :, 6:9] = u + [0.0, 0.0, self._weight_ff]
            else:
                cmd[0, :, 3:6] = u
            self.sim.state_control(cmd)
            self.sim.step(per_tick)
            self._read()
        return self.state

    @property
    def positions(self) -> np.ndarray:
        return self._p

    @property
    def velocities(self) -> np.ndarray:
        return self._v
