"""What a ch. 7 mission is made of, decided from the scenario before it flies: the grid, the
path and the leader's speed, the controller's gains, and the rendezvous (where each agent
starts and the lines into the grid, when there is one).

With `rendezvous_start` set, the swarm first flies from there into its grid along synchronised
lines (planners.rendezvous) at the initial altitude, and the mission starts once every agent
has reached its cell; the agents decide that together from their state messages.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mascot.planners.grid_formation import GridLayout, formation_offsets
from mascot.planners.paths import ArcLengthPath
from mascot.planners.rendezvous import RendezvousLines
from mascot.swarm.altitude import AltitudeMap
from mascot.systems.grid.agents import GridAgent, Rendezvous

__all__ = ["GridPlan"]


@dataclass(frozen=True)
class GridPlan:
    """A ch. 7 mission's configuration (built by `mascot.systems.grid.build.grid_plan`)."""

    layout: GridLayout
    path: ArcLengthPath
    path_speed: float  # m/s, speed of the leader's carrot along the path
    altitude: AltitudeMap
    z0: float  # m, initial altitude
    kp: float
    kd: float
    m: float
    gamma: float
    corner_rule: str  # "blend" or "thesis", see grid_reference
    ts: float
    max_time: float  # s of mission (the rendezvous comes on top)
    aperture_deg: float
    r_safe: float
    area_vertices: np.ndarray  # (V, 2) m, the target area's polygon, counter-clockwise
    rendezvous_start: np.ndarray | None = None  # (N, 2) m, agent a starts here for cell a
    rendezvous_speed: float = 0.5  # m/s of the longest line's reference
    rendezvous_tolerance: float = 0.1  # m (and m/s): every agent at its cell, nearly at rest
    rendezvous_settle_s: float = 120.0  # s allowed after the lines' references have arrived
    goal_tolerance: float = 1.0  # m, leader distance to the path's end that completes it

    @property
    def tan_half(self) -> float:
        return float(np.tan(np.deg2rad(self.aperture_deg) / 2))

    @property
    def mission_steps(self) -> int:
        return int(round(self.max_time / self.ts))

    def grid_at_start(self) -> np.ndarray:
        """(N, 2) m, the admissible grid around the path's start at the initial altitude."""
        d0 = self.z0 * self.tan_half
        return self.path.start + formation_offsets(self.layout, half_side=d0, gamma=self.gamma)

    def start(self) -> np.ndarray:
        """(N, 3) m, where each agent takes off: its line's start, or its cell of the grid."""
        xy = self.grid_at_start() if self.rendezvous_start is None else self.rendezvous_start
        return np.column_stack([xy, np.full(len(xy), self.z0)])

    def rendezvous(self) -> Rendezvous | None:
        if self.rendezvous_start is None:
            return None
        lines = RendezvousLines(
            np.asarray(self.rendezvous_start, dtype=float),
            self.grid_at_start(),
            speed_mps=self.rendezvous_speed,
        )
        budget = int(np.ceil((lines.duration_s + self.rendezvous_settle_s) / self.ts))
        return Rendezvous(lines, self.rendezvous_tolerance, budget)

    def agents(self) -> list[GridAgent]:
        """The agents of this mission, leader first."""
        shared = dict(
            ts=self.ts,
            kp=self.kp,
            kd=self.kd,
            m=self.m,
            gamma=self.gamma,
            corner_rule=self.corner_rule,
            tan_half=self.tan_half,
            altitude=self.altitude,
            z0=self.z0,
            start=self.start(),
            rendezvous=self.rendezvous(),
        )
        leader = GridAgent(
            0,
            self.layout,
            path=self.path,
            path_speed=self.path_speed,
            steps=self.mission_steps,
            **shared,
        )
        return [leader] + [
            GridAgent(a, self.layout, **shared) for a in range(1, self.layout.n_agents)
        ]
