"""The ch. 5 leader's reference: the online coverage planner (`planners.online_coverage`).

The agents are the leader-follower ones (`swarm.leader_follower.agents`): the leader takes its
reference from a `LeaderReference`, here the planner, which works from the footprints the swarm
reports.
Every sample the leader knows each agent's position and altitude from its `StateMsg`, hence
its footprint (Eq. (4.8)); the planner adds them to its raster of the covered area and, in the
tracking state, decides the step d of the reference (Algorithm 1). The NMPC's reference over
its horizon is X-bar(t+k) = X_1(t) + k d, k = 1..Np: the point d ahead of the leader,
extrapolated. In recovery (J_1,S has no path term) the planner holds, as the ch. 4 leader holds
its path progress.
"""

from __future__ import annotations

import numpy as np

from mascot.planners.online_coverage import OnlineCoveragePlanner

__all__ = ["PlannerReference"]


class PlannerReference:
    """`LeaderReference` of the ch. 5 leader (module docstring)."""

    def __init__(self, planner: OnlineCoveragePlanner, *, tan_half: float, n_p: int) -> None:
        self.planner = planner
        self.tan_half = tan_half
        self.k = np.arange(1, n_p + 1)[:, None]

    def reset(self) -> None:
        self.planner.reset()
        self._point = np.zeros(2)
        self._p = 0.0
        self._turning = False

    def horizon(self, k: int, swarm: np.ndarray, recovery: bool) -> np.ndarray:
        centres, half = swarm[:, :2], swarm[:, 2] * self.tan_half
        self.planner.observe(k, centres, half)
        d = np.zeros(2)
        if not recovery:
            step = self.planner.plan(k, centres, half)
            d, self._p, self._turning = step.d, step.p, step.turning
        ref = swarm[0, :2] + self.k * d
        self._point = ref[0]
        return ref

    def advance(self, recovery: bool) -> dict:
        return {
            "path_point": self._point,
            "planner_p": self._p,
            "turning": self._turning,
            "done": self.planner.done,
        }
