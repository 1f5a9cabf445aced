"""The agents' commands on crazyflow's simulator (`plant.kind = "crazyflow"`, the extra
`mascot[crazyflow]`): a third-party physics engine (JAX; first-principles Crazyflie dynamics
with rotor dynamics and drag, and its Mellinger attitude controller) behind the same `Plant`
calls as `runtime.quadrotor.QuadrotorPlant`.

What runs where: the thesis' velocity stages, (i) thrust and (ii) roll/pitch clamped to
+-15 deg (`controllers.low_level.CascadedVelocityLoop.tilt_and_thrust`), run here at 120 Hz on
crazyflow's state; crazyflow takes that attitude and thrust (its attitude interface) and does
stage (iii) and the physics at 600 Hz. Its own position/velocity controller is not used: fed
velocity commands with the position setpoint pinned to the measured position it tracks them,
but without a tilt limit it rolled the ch. 6 drones over on a combined 1.4 m/s horizontal and
1 m/s descending command (experiment A, seed 0: four of five hit the floor within 1.5 s).

The thesis' mass and inertia (Table 6.1, or `plant.mass_kg`, `plant.inertia_kgm2`) replace
those of crazyflow's Crazyflie model (`DRONE`); its motors (thrust limit 4 x 0.12 N), rotor
dynamics, drag and attitude gains are its own. The drones start hovering: at rest, level, the
rotors at the speed whose thrust is the weight.
"""

from __future__ import annotations

import contextlib
import io
import math
import warnings

import numpy as np

from mascot.controllers.low_level import CascadedVelocityLoop, LowLevelGains
from mascot.models.quadrotor import GRAVITY, QuadrotorParams
from mascot.runtime.plant import Dynamics

__all__ = ["EXTRA_HINT", "CrazyflowPlant", "require_crazyflow"]

EXTRA_HINT = "crazyflow is not installed: pip install 'mascot[crazyflow]'"
RATE_HZ = 120  # the velocity stages (Sec. 6.6.2)
PHYSICS_HZ = 600  # crazyflow's dynamics and attitude controller
# Of crazyflow's Crazyflie models, the one nearest Table 6.1 (its controller assumes 29 g).
DRONE = "cf2x_L250"


def _mujoco_warning(message: str) -> None:
    """MuJoCo writes its warnings to MUJOCO_LOG.TXT in the working directory, a file mascot
    must not leave in a user's folder: they become Python warnings instead, but for the one
    crazyflow causes on every build (its scene spec attached without a name prefix)."""
    if "empty prefix" not in message:
        warnings.warn(f"mujoco: {message.strip()}", RuntimeWarning, stacklevel=2)


def require_crazyflow() -> None:
    """ImportError saying how to install the extra, unless crazyflow can be imported."""
    try:
        import crazyflow  # noqa: F401
    except ImportError as exc:
        raise ImportError(EXTRA_HINT) from exc


class CrazyflowPlant:
    """N drones in one crazyflow world, starting hovering at x0's positions and velocities;
    ceil(120 ts) velocity ticks per control step `ts` (12 at 0.1 s, 2 at ch. 7's 0.01 s),
    each a whole number of physics steps."""

    def __init__(
        self,
        model: Dynamics,
        x0: np.ndarray,
        *,
        ts: float,
        params: QuadrotorParams,
        gains: LowLevelGains,
    ) -> None:
        require_crazyflow()
        with contextlib.redirect_stdout(io.StringIO()):  # mujoco.mjx prints on import
            import jax.numpy as jnp
            import mujoco
            from crazyflow.control import Control
            from crazyflow.control.core import load_params
            from crazyflow.sim import Sim

        self.model = model
        self.n_u = model.n_u
        self.x0 = np.array(x0, dtype=float)
        n = len(self.x0)
        self.ticks = max(1, math.ceil(ts * RATE_HZ - 1e-9))
        self.dt = ts / self.ticks
        self.physics_per_tick = round(self.dt * PHYSICS_HZ)
        if not math.isclose(self.physics_per_tick, self.dt * PHYSICS_HZ, rel_tol=1e-9):
            raise ValueError(
                f"simulation.ts_s: with crazyflow a control period is a whole number of its "
                f"{PHYSICS_HZ} Hz physics steps per 120 Hz velocity tick (got {ts:g} s; 0.1 and "
                "0.01 s are)"
            )
        self.acceleration = model.command == "acceleration"
        mujoco.set_mju_user_warning(_mujoco_warning)
        with warnings.catch_warnings():
            # the same, raised by crazyflow itself
            warnings.filterwarnings("ignore", message=".*empty prefix")
            self.sim = Sim(n_worlds=1, n_drones=n, drone=DRONE, control=Control.attitude,
                           freq=PHYSICS_HZ, attitude_freq=PHYSICS_HZ, device="cpu")  # fmt: skip
        j = jnp.diag(jnp.array(params.inertia_kgm2))
        for name in ("data", "default_data"):  # the reset copies default_data
            data = getattr(self.sim, name)
            shape = data.params.J.shape
            p = data.params.replace(
                mass=jnp.full_like(data.params.mass, params.mass_kg),
                J=jnp.broadcast_to(j, shape),
                J_inv=jnp.broadcast_to(jnp.linalg.inv(j), shape),
            )
            setattr(self.sim, name, data.replace(params=p))
        core = load_params("mellinger", DRONE)["core"]
        max_thrust = 4.0 * float(core["thrust_max"])
        # The velocity stages see crazyflow's thrust limit, not Table 6.1's T/W.
        own = QuadrotorParams(
            mass_kg=params.mass_kg,
            inertia_kgm2=params.inertia_kgm2,
            thrust_to_weight=max_thrust / (params.mass_kg * GRAVITY),
            moment_scale_nm=params.moment_scale_nm,
        )
        self.loop = CascadedVelocityLoop(own, gains)
        self._max_thrust = max_thrust
        c0, c1, c2 = (float(c) for c in core["rpm2thrust"])  # a rotor's thrust polynomial
        quarter = params.mass_kg * GRAVITY / 4.0
        self._hover_rpm = (-c1 + math.sqrt(c1 * c1 - 4.0 * c2 * (c0 - quarter))) / (2.0 * c2)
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
        self.integral = (np.zeros(len(self.x0)),) * 3
        self._read()

    def _read(self) -> None:
        s = self.sim.data.states
        self._p = np.asarray(s.pos[0], dtype=float)
        self._v = np.asarray(s.vel[0], dtype=float)
        self._q = np.asarray(s.quat[0], dtype=float)[:, [3, 0, 1, 2]]  # x, y, z, w -> w, x, y, z
        self.state = self.model.from_motion(self._p, self._v)

    def actuate(self, commands: np.ndarray) -> np.ndarray:
        u = np.asarray(commands, dtype=float)
        v_start = self._v.copy()
        a_ff = tuple(u.T) if self.acceleration else (0.0, 0.0, 0.0)
        cmd = np.zeros((1, len(self.x0), 4))  # roll, pitch, yaw (0), thrust N
        for j in range(self.ticks):
            v_sp = v_start + u * (j * self.dt) if self.acceleration else u
            x = (*self._p.T, *self._v.T, *self._q.T)
            a0, roll, pitch, self.integral = self.loop.tilt_and_thrust(
                x, self.integral, tuple(v_sp.T), a_ff, self.dt
            )
            cmd[0, :, 0], cmd[0, :, 1] = roll, pitch
            cmd[0, :, 3] = 0.5 * (a0 + 1.0) * self._max_thrust
            self.sim.attitude_control(cmd)
            self.sim.step(self.physics_per_tick)
            self._read()
        return self.state

    @property
    def positions(self) -> np.ndarray:
        return self._p

    @property
    def velocities(self) -> np.ndarray:
        return self._v
