"""The ch. 5 mission: the ch. 4 mission (`systems.path_nmpc.mission`) whose leader plans
online; it ends when the planner reports the area's lowest edge covered (Sec. 5.5)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mascot.runtime.executor import ExecutorTrace
from mascot.systems.online_planner.result import CoverageResult
from mascot.systems.path_nmpc.mission import SwarmMission

__all__ = ["CoverageMission"]

_PLOT_POINTS = 2000  # the planned path is thinned to this many points for plots


@dataclass
class CoverageMission(SwarmMission):
    """A wired ch. 5 mission (`path` is None: the leader's reference is planned online)."""

    result_type = CoverageResult

    def _stop(self, k: int, states: np.ndarray, info: list[dict]) -> bool:
        return bool(info[0]["done"])

    def _reference(self, trace: ExecutorTrace) -> dict[str, np.ndarray]:
        planned = trace.agent_info[0].get("path_point", np.zeros((0, 2)))
        path_ref = np.vstack([self.initial_positions[0, :2], planned])
        keep = np.unique(np.linspace(0, len(path_ref) - 1, _PLOT_POINTS).astype(int))
        return {"path_ref": path_ref, "path_xy": path_ref[keep]}

    def _extra(self, trace: ExecutorTrace) -> dict:
        leader = trace.agent_info[0]
        return {
            "planner_p": np.asarray(leader.get("planner_p", np.zeros(0)), dtype=float),
            "turning": np.asarray(leader.get("turning", np.zeros(0)), dtype=bool),
        }
