"""The altitude map H(b): from the bandwidth an agent measures to the altitude it should fly
at, Eq. (4.19) (ch. 4, 5, 7; ch. 6 uses the same map with its own ranges, Sec. 6.4).

One object per scenario, handed to every agent and to the result builders, so the map is stated
once: `AltitudeMap(b_min, b_max, z_min, z_max)(b)` for the one value an agent measures each
step (plain float arithmetic: a NumPy call on a scalar costs more than the map itself), and
`AltitudeMap.over(b)` on arrays; both give the same bits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mascot.environment.bandwidth import reference_altitude

__all__ = ["AltitudeMap"]


@dataclass(frozen=True)
class AltitudeMap:
    """H(b) of Eq. (4.19): z_min below b_min, z_max above b_max, linear in between.

    b_min, b_max kbit/s (or ch. 6's bandwidth units); z_min, z_max m.
    """

    b_min: float
    b_max: float
    z_min: float
    z_max: float

    def __post_init__(self) -> None:
        if not self.b_max > self.b_min:
            raise ValueError(f"AltitudeMap: b_max ({self.b_max}) must be > b_min ({self.b_min})")

    def __call__(self, b: float) -> float:
        """H(b) of one measured bandwidth, m (the operations of `reference_altitude`, in the
        same order, on Python floats)."""
        slope = (self.z_max - self.z_min) / (self.b_max - self.b_min)
        return min(max(slope * b + self.z_max - slope * self.b_max, self.z_min), self.z_max)

    def over(self, b: np.ndarray) -> np.ndarray:
        """H(b) elementwise on an array of bandwidths (any shape), m."""
        return reference_altitude(
            b, b_min=self.b_min, b_max=self.b_max, z_min=self.z_min, z_max=self.z_max
        )
