"""The result base every swarm shares (`SwarmTrace`), saved as `trace.npz`.

Axis convention: `(time, agent, dim)`. Sample `k` is time `k * ts_s`; arrays of states have
`T + 1` samples (initial state included), arrays of inputs and per-step solver data have `T`.
Agent 0 is the leader.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
import shapely

from mascot.runtime.trace import LegacyFields, NpzTrace

__all__ = ["SwarmTrace"]


def _corners(bounds: np.ndarray) -> np.ndarray:
    """(4, 2) m, the corners of the rectangle (xmin, ymin, xmax, ymax), counter-clockwise."""
    xmin, ymin, xmax, ymax = bounds
    return np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]], dtype=float)


@dataclass(frozen=True)
class SwarmTrace(NpzTrace):
    """What every swarm result has, SI units, axis convention `(time, agent, dim)`.

    Attributes
    ----------
    time : (T+1,) s
    positions : (T+1, N, 3) m, columns x, y, z
    inputs : (T, N, 3) the commands applied over [t_k, t_k+1) (velocities m/s for (4.1),
        accelerations m/s^2 for (7.1))
    bandwidth : (T+1, N) kbit/s measured by each agent at its position
    path_ref : (T+1, 2) m, the leader's reference point on the path
    path_xy : (M, 2) m, the predefined path sampled densely (for plots)
    area_vertices : (V, 2) m, the target area's polygon, counter-clockwise (not closed); a
        trace written before it has `area_bounds` instead, read as the rectangle's corners
    bandwidth_grid : (ny, nx) kbit/s, bandwidth at the grid nodes (for plots)
    bandwidth_cell_m : node spacing of `bandwidth_grid`, m, the nodes starting at the area's
        (xmin, ymin) (the last ones may lie beyond xmax, ymax); nan in a trace written before
        it existed
    messages_sent, bytes_sent : (N,) int, what each agent sent over the run
    messages_lost : (N,) int, copies of messages lost on the way to each agent (empty in a
        trace written before it existed)
    exchange_rounds : (T,) int, exchange rounds the executor ran in each step
    ts_s : control period, s
    aperture_deg : camera aperture phi, deg
    r_safe_m : safety radius R_safe, m (agents must stay 2 R_safe apart)
    mission_complete : the leader reached the end of the path before the time limit
    """

    time: np.ndarray
    positions: np.ndarray
    inputs: np.ndarray
    bandwidth: np.ndarray
    path_ref: np.ndarray
    path_xy: np.ndarray
    area_vertices: np.ndarray
    bandwidth_grid: np.ndarray
    messages_sent: np.ndarray
    bytes_sent: np.ndarray
    exchange_rounds: np.ndarray
    ts_s: float
    aperture_deg: float
    r_safe_m: float
    mission_complete: bool
    bandwidth_cell_m: float = field(default=math.nan, kw_only=True)
    messages_lost: np.ndarray = field(default_factory=lambda: np.zeros(0, int), kw_only=True)

    LEGACY_FIELDS: ClassVar[LegacyFields] = {"area_vertices": ("area_bounds", _corners)}
    # The metrics `mascot compare` shows side by side (a comparison shows those every run's
    # result declares).
    HEADLINE_METRICS: ClassVar[tuple[str, ...]] = ("mission_time_s", "min_distance_m")

    @property
    def area_polygon(self) -> shapely.Polygon:
        """The target area, m."""
        return shapely.Polygon(self.area_vertices)

    @property
    def area_bounds(self) -> np.ndarray:
        """(4,) m, (xmin, ymin, xmax, ymax) of the target area."""
        return np.array(self.area_polygon.bounds)

    @property
    def n_agents(self) -> int:
        return self.positions.shape[1]

    @property
    def half_sides(self) -> np.ndarray:
        """(T+1, N) m, half side of each square footprint, Eqs. (4.8)/(7.2): z tan(phi/2)."""
        return self.positions[:, :, 2] * np.tan(np.deg2rad(self.aperture_deg) / 2.0)

    def phase(self, k: int) -> str:
        """The swarm's state at sample k, as the animation's title names it ("" if the
        system has no phases)."""
        return ""

    def animate(self, path: str | Path) -> Path:
        """Write the mission's top-view animation as a GIF (`plots.animation`)."""
        from mascot.plots.animation import save_mission_gif

        return save_mission_gif(self, path)
