"""The ch. 4 leader's reference: a point advancing along the predefined path (Sec. 4.2).

The agents are the leader-follower ones (`mascot.swarm.leader_follower.agents`); the leader
takes its reference from this `LeaderReference`.
"""

from __future__ import annotations

import numpy as np

from mascot.planners.paths import ArcLengthPath

__all__ = ["PathReference"]


class PathReference:
    """The ch. 4 reference: a point advancing at `speed` m/s along a predefined path."""

    def __init__(self, path: ArcLengthPath, speed: float, ts: float, n_p: int) -> None:
        self.path = path
        self.speed = speed
        self.ts = ts
        self.n_p = n_p

    def reset(self) -> None:
        self.sigma = 0.0  # m, arc length of the leader's reference on the path

    def horizon(self, k: int, swarm: np.ndarray, recovery: bool) -> np.ndarray:
        return self.path.point(self.sigma + self.speed * self.ts * np.arange(1, self.n_p + 1))

    def advance(self, recovery: bool) -> dict:
        if not recovery:  # the leader holds its path progress in recovery (J_1,S)
            self.sigma = min(self.sigma + self.speed * self.ts, self.path.length)
        at_end = self.sigma >= self.path.length
        return {"path_point": self.path.point(self.sigma), "at_end": at_end}
