"""Leader reference trajectories of thesis ch. 6 (Sec. 6.6.3), functions of time in 3D.

- experiments A and B: a lawnmower over the rectangle, flown at constant speed and altitude;
- experiment C: a figure-eight (a lemniscate of Gerono) with a vertical oscillation, timed so
  its peak planar speed is the given one (1 m/s, against the 0.7 m/s of the lawnmower).

The thesis names the shapes only; their sizes are scenario keys (docs/scenarios.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from mascot.planners.paths import ArcLengthPath, road_path

__all__ = ["FigureEight", "PathAtSpeed", "Trajectory", "lawnmower_path"]


class Trajectory(Protocol):
    """A reference p(t) (3,) m for t in [0, duration_s] (held at its end after that)."""

    @property
    def duration_s(self) -> float: ...

    def positions(self, t: np.ndarray) -> np.ndarray:
        """Reference positions (len(t), 3) m at times t, s."""
        ...


def lawnmower_path(
    *, width: float, height: float, lane_spacing: float, margin: float, corner_radius: float
) -> ArcLengthPath:
    """Lanes along x over [0, width], the first at y = margin, then every lane_spacing while
    y <= height - margin, alternating direction, joined by rounded corners."""
    lanes = np.arange(margin, height - margin + 1e-9, lane_spacing)
    if len(lanes) == 0:
        lanes = np.array([height / 2])
    waypoints = []
    for i, y in enumerate(lanes):
        xs = (0.0, width) if i % 2 == 0 else (width, 0.0)
        waypoints += [(xs[0], y), (xs[1], y)]
    return road_path(waypoints=np.array(waypoints), corner_radius=corner_radius)


@dataclass(frozen=True)
class PathAtSpeed:
    """A planar path flown at `speed` m/s and constant `altitude` m."""

    path: ArcLengthPath
    speed: float
    altitude: float

    @property
    def duration_s(self) -> float:
        return self.path.length / self.speed

    def positions(self, t: np.ndarray) -> np.ndarray:
        xy = self.path.point(self.speed * np.asarray(t, dtype=float))
        return np.column_stack([xy, np.full(len(xy), self.altitude)])


@dataclass(frozen=True)
class FigureEight:
    """x = c_x + a sin(w t), y = c_y + a/2 sin(2 w t), z = z_0 + a_z sin(w t), with
    w = speed / (a sqrt(2)) so the planar speed peaks (at the crossing) at `speed`."""

    centre: tuple[float, float]
    half_width: float
    altitude: float
    z_amplitude: float
    laps: float
    speed: float

    @property
    def omega(self) -> float:
        return self.speed / (self.half_width * np.sqrt(2.0))

    @property
    def duration_s(self) -> float:
        return 2.0 * np.pi * self.laps / self.omega

    def positions(self, t: np.ndarray) -> np.ndarray:
        th = self.omega * np.clip(np.asarray(t, dtype=float), 0.0, self.duration_s)
        a = self.half_width
        return np.column_stack(
            [
                self.centre[0] + a * np.sin(th),
                self.centre[1] + 0.5 * a * np.sin(2.0 * th),
                self.altitude + self.z_amplitude * np.sin(th),
            ]
        )
