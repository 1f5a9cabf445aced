"""What a drone's sensors give it each control step, in every swarm: its position (GNSS and
altimeter), its velocity, and the bandwidth of its link at that position (Sec. 4.5, 6.4).

`BandwidthSensors` reads them from the plant's true states and the scenario's bandwidth field;
an agent never sees anything else of the world.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from mascot.runtime.plant import Plant

__all__ = ["BandwidthSensors", "Measurement"]


class Measurement(NamedTuple):
    """One agent's reading: position (3,) m, velocity (3,) m/s (for a single integrator, the
    input it flew over the last sample), the bandwidth at its position, kbit/s."""

    position: np.ndarray
    velocity: np.ndarray
    bandwidth: float


class BandwidthSensors:
    """The sensors of a swarm over a bandwidth field b(x, y) (`environment.bandwidth`)."""

    def __init__(self, field: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> None:
        self.field = field

    def __call__(self, k: int, t: float, plant: Plant) -> list[Measurement]:
        p, v = plant.positions, plant.velocities
        b = self.field(p[:, 0], p[:, 1])
        return list(map(Measurement, p, v, b.tolist()))
