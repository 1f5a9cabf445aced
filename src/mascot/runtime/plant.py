"""The world the agents act on: a `Plant` holds every agent's true state and applies their
commands one control step at a time.

`ModelPlant` is the controller's own model: the same object the agents' controllers predict
with (`models.dynamics`), so a test of its NumPy step against its CasADi twin covers both the
plant and the prediction. Another plant (a rigid-body quadrotor, a third-party simulator)
implements the same calls; the executor and the agents do not change. What an agent may know
of the true state goes through the system's sensors, which read the plant's `positions` and
`velocities`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

__all__ = ["CommandDelay", "Dynamics", "ModelPlant", "Plant", "Sensors", "WallClock"]


class Dynamics(Protocol):
    """A discrete-time model x(k+1) = f(x(k), u(k)) (see `models.dynamics`)."""

    n_x: int
    n_u: int
    command: str  # what an input is: "velocity" (m/s) or "acceleration" (m/s^2)

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """NumPy step on (..., n_x) states and (..., n_u) inputs."""

    def step_casadi(self, x: Any, u: Any) -> Any:
        """The CasADi twin of `step` (same equation, symbolic)."""

    def position(self, x: np.ndarray) -> np.ndarray:
        """(..., 3) m, the position part of states (..., n_x)."""

    def velocity(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(..., 3) m/s, the velocity of states (..., n_x) reached under the inputs u."""

    def from_motion(self, p: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(..., n_x), the state of a body at positions p (..., 3) moving at velocities v."""


class Plant(Protocol):
    """The true states of all N agents of a run.

    state : (N, n_x) in the coordinates of the agents' model (what a trace records)
    positions, velocities : (N, 3) m, m/s (what the sensors read)
    n_u : the inputs per agent `actuate` takes
    """

    state: np.ndarray
    n_u: int

    def reset(self) -> None:
        """Back to the initial states."""

    def actuate(self, commands: np.ndarray) -> np.ndarray:
        """Apply the inputs (N, n_u) over one control step; return the new `state`."""

    @property
    def positions(self) -> np.ndarray: ...

    @property
    def velocities(self) -> np.ndarray: ...


# sense(k, t, plant) -> one measurement per agent, read from the plant's true states.
Sensors = Callable[[int, float, Plant], list[Any]]


class ModelPlant:
    """The true states (N, n_x) of all agents, advanced by `model` one control step at a time
    (the controller's own model: the prediction and the plant are one object)."""

    def __init__(self, model: Dynamics, x0: np.ndarray) -> None:
        self.model = model
        self.n_u = model.n_u
        self.x0 = np.array(x0, dtype=float)
        if self.x0.ndim != 2 or self.x0.shape[1] != model.n_x:
            raise ValueError(f"initial states must be (N, {model.n_x}), not {self.x0.shape}")
        self.reset()

    def reset(self) -> None:
        self.state = self.x0.copy()
        self._u = np.zeros((len(self.x0), self.model.n_u))  # every agent starts at rest

    def actuate(self, commands: np.ndarray) -> np.ndarray:
        self._u = commands
        self.state = self.model.step(self.state, commands)
        return self.state

    @property
    def positions(self) -> np.ndarray:
        return self.model.position(self.state)

    @property
    def velocities(self) -> np.ndarray:
        return self.model.velocity(self.state, self._u)


class _Wrapper:
    """A plant that changes how commands reach `plant` and keeps everything else of it."""

    plant: Plant

    @property
    def state(self) -> np.ndarray:
        return self.plant.state

    @property
    def positions(self) -> np.ndarray:
        return self.plant.positions

    @property
    def velocities(self) -> np.ndarray:
        return self.plant.velocities


class CommandDelay(_Wrapper):
    """A plant whose commands arrive one control step late (a real link's delay): the command
    of step k is applied over step k + 1, and every agent hovers in place (zero input) over
    the first step. Everything else is the wrapped plant's."""

    def __init__(self, plant: Plant) -> None:
        self.plant = plant
        self.n_u = plant.n_u
        self.reset()

    def reset(self) -> None:
        self.plant.reset()
        self._pending = np.zeros((len(self.plant.positions), self.n_u))

    def actuate(self, commands: np.ndarray) -> np.ndarray:
        applied, self._pending = self._pending, np.array(commands, dtype=float)
        return self.plant.actuate(applied)


class WallClock(_Wrapper):
    """A plant paced to the wall clock: the commands of control step k are applied at
    t0 + (k + 1) ts of real time, t0 the first actuation's start (the agents' calls of a step
    then have ts of real time, as on a drone's 10 Hz loop). A step whose calls took longer
    is applied at once and counted as a deadline miss (`misses`; `worst_s` the longest a
    step's work took, from one actuation to the next, the first step's aside). Everything
    else is the wrapped plant's, so the run's numbers are unchanged."""

    def __init__(self, plant: Plant, ts: float) -> None:
        self.plant, self.ts = plant, ts
        self.n_u = plant.n_u
        self.reset()

    def reset(self) -> None:
        self.plant.reset()
        self._k, self._t0, self._last = 0, None, None
        self.misses, self.steps, self.worst_s = 0, 0, 0.0

    def actuate(self, commands: np.ndarray) -> np.ndarray:
        now = time.monotonic()
        if self._t0 is None:  # the first step: its calls started the clock
            self._t0, self._last = now - self.ts, now
        self.worst_s = max(self.worst_s, now - self._last)
        deadline = self._t0 + (self._k + 1) * self.ts
        if now > deadline:
            self.misses += 1
        else:
            time.sleep(deadline - now)
        self._k += 1
        self.steps += 1
        self._last = time.monotonic()
        return self.plant.actuate(commands)
