"""The world the agents act on: every agent's true state under one dynamics model.

The model is the same object the agents' controllers predict with (`models.dynamics`), so a
test of its NumPy step against its CasADi twin covers both the plant and the prediction.
What an agent may know of the true state goes through `sense`, the system's sensors.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

__all__ = ["Dynamics", "Plant", "Sensors"]


class Dynamics(Protocol):
    """A discrete-time model x(k+1) = f(x(k), u(k)) (see `models.dynamics`)."""

    n_x: int
    n_u: int

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """NumPy step on (..., n_x) states and (..., n_u) inputs."""

    def step_casadi(self, x: Any, u: Any) -> Any:
        """The CasADi twin of `step` (same equation, symbolic)."""


# sense(k, t, states) -> one measurement per agent, read from the true states (N, n_x).
Sensors = Callable[[int, float, np.ndarray], list[Any]]


class Plant:
    """The true states (N, n_x) of all agents, advanced by `model` one control step at a time."""

    def __init__(self, model: Dynamics, x0: np.ndarray) -> None:
        self.model = model
        self.x0 = np.array(x0, dtype=float)
        if self.x0.ndim != 2 or self.x0.shape[1] != model.n_x:
            raise ValueError(f"initial states must be (N, {model.n_x}), not {self.x0.shape}")
        self.reset()

    def reset(self) -> None:
        self.state = self.x0.copy()

    def actuate(self, commands: np.ndarray) -> np.ndarray:
        """Apply the inputs (N, n_u) over one control step; return the new states."""
        self.state = self.model.step(self.state, commands)
        return self.state
