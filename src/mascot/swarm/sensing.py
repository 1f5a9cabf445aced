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
    """The sensors of a swarm over a bandwidth field b(x, y) (`environment.bandwidth`): the
    plant's positions and velocities with zero-mean Gaussian noise of the given standard
    deviations per axis (0: exact), drawn from (seed, k) so each step's draw is the same
    however often a run is repeated; the bandwidth at the true position (the link is where
    the drone is, not where it thinks it is)."""

    def __init__(
        self,
        field: Callable[[np.ndarray, np.ndarray], np.ndarray],
        *,
        position_noise_m: float = 0.0,
        velocity_noise_mps: float = 0.0,
        seed: int = 0,
    ) -> None:
        self.field = field
        self.position_noise_m, self.velocity_noise_mps = position_noise_m, velocity_noise_mps
        self.seed = seed

    def __call__(self, k: int, t: float, plant: Plant) -> list[Measurement]:
        p, v = plant.positions, plant.velocities
        b = self.field(p[:, 0], p[:, 1])
        if self.position_noise_m or self.velocity_noise_mps:
            rng = np.random.default_rng((self.seed, k))
            p = p + self.position_noise_m * rng.standard_normal(p.shape)
            v = v + self.velocity_noise_mps * rng.standard_normal(v.shape)
        return list(map(Measurement, p, v, b.tolist()))
