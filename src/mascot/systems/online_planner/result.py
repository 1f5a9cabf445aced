"""Result container of a ch. 5 mission (saved as `trace.npz`), and the fields its leader's
planner adds to it from the executor's trace."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mascot.runtime.executor import ExecutorTrace
from mascot.swarm.leader_follower.result import LeaderFollowerResult

__all__ = ["CoverageResult", "planner_fields"]

_PLOT_POINTS = 2000  # the planned path is thinned to this many points for plots


@dataclass(frozen=True)
class CoverageResult(LeaderFollowerResult):
    """A ch. 5 mission: a `LeaderFollowerResult` whose `path_ref` is the planner's reference (the
    planned path, one point per sample) and `path_xy` that path thinned for plots.

    Attributes
    ----------
    planner_p : (T,) percent, the overlap p the planner decided step k on (in a turn the
        overlap with the region beyond the lateral border; Algorithm 1)
    turning : (T,) bool, the planner was in a turning manoeuvre at step k
    """

    planner_p: np.ndarray
    turning: np.ndarray


def planner_fields(trace: ExecutorTrace, start: np.ndarray) -> dict[str, np.ndarray]:
    """The `CoverageResult` fields of the leader's reports: `path_ref` (its reference at every
    sample, from its take-off point `start` (2,) m), `path_xy` (that path thinned for plots),
    `planner_p` and `turning`."""
    leader = trace.agent_info[0]
    path_ref = np.vstack([start, leader.get("path_point", np.zeros((0, 2)))])
    keep = np.unique(np.linspace(0, len(path_ref) - 1, _PLOT_POINTS).astype(int))
    return {
        "path_ref": path_ref,
        "path_xy": path_ref[keep],
        "planner_p": np.asarray(leader.get("planner_p", np.zeros(0)), dtype=float),
        "turning": np.asarray(leader.get("turning", np.zeros(0)), dtype=bool),
    }
