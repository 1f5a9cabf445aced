"""Result container of a grid-formation mission (thesis ch. 7) and its `trace.npz` form.

Axis convention `(time, agent, dim)` as in every `SwarmTrace`; sample k is time k * ts_s.
States have T + 1 samples, inputs and references T (the reference of step k is computed from
the state at sample k). Agent a sits in grid cell `cells[a]`; agent 0 is the leader at (0, 0).
Samples before `mission_start` are the rendezvous (none when the swarm starts in its grid).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from mascot.swarm.trace import SwarmTrace

__all__ = ["GridResult"]


@dataclass(frozen=True)
class GridResult(SwarmTrace):
    """A ch. 7 mission (`SwarmTrace` and what the grid agents add); `inputs` are the
    accelerations of Eq. (7.27), `path_ref` is the path's start during the rendezvous.

    Attributes
    ----------
    velocities : (T+1, N, 3) m/s
    references : (T, N, 3) m, (x^r, y^r, z^r): Eqs. (7.3)-(7.26) and (4.19)
    cells : (N, 2) int, (row, col) of each agent
    rendezvous_start : (N, 2) m, where the agents started (equal to the grid when none)
    m_mps : velocity bound M of (7.27), m/s
    kp, kd : gains K_p 1/s^2, K_d 1/s of (7.27)
    path_speed_mps : speed of the leader's carrot along the path, m/s
    gamma_m : overlap parameter gamma, m
    mission_start : index of the first mission sample (rendezvous samples come before it)
    rendezvous_converged : every agent reached its cell (True when there was no rendezvous)
    """

    velocities: np.ndarray
    references: np.ndarray
    cells: np.ndarray
    rendezvous_start: np.ndarray
    m_mps: float
    kp: float
    kd: float
    path_speed_mps: float
    gamma_m: float
    mission_start: int
    rendezvous_converged: bool

    def mission(self, every: int = 1) -> slice:
        """Slice of the state samples of the mission proper, every `every`-th sample."""
        return slice(self.mission_start, None, every)

    INPUT_KIND: ClassVar[str] = "acceleration"  # (7.27); what a bag records them as
    HEADLINE_METRICS: ClassVar[tuple[str, ...]] = (
        "covered_area_m2",
        "covered_area_in_target_m2",
        "circularity_mean",
        "circularity_min",
        "coverage_gap_time_s",
        "mission_time_s",
        "min_distance_m",
    )

    def phase(self, k: int) -> str:
        """'rendezvous' before the mission starts, then 'mission'."""
        return "rendezvous" if k < self.mission_start else "mission"
