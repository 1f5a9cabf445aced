"""Wiring of a ch. 4 mission from its scenario: the leader-follower swarm
(`swarm.leader_follower`) whose leader follows a point along the predefined path."""

from __future__ import annotations

import numpy as np

from mascot.controllers.mpc import require_backend
from mascot.errors import ConfigError
from mascot.planners.paths import ArcLengthPath
from mascot.swarm.leader_follower.result import LeaderFollowerResult
from mascot.swarm.leader_follower.wiring import leader_follower_mission
from mascot.swarm.mission import Mission
from mascot.swarm.world import area_polygon, check_path, check_start_separation, inside_area
from mascot.systems.path_nmpc.reference import PathReference
from mascot.systems.path_nmpc.schema import SwarmPathScenario

__all__ = ["GOAL_TOLERANCE_M", "build_swarm_mission", "check_geometry", "initial_positions"]

GOAL_TOLERANCE_M = 1.0  # the leader within this distance of the path's end completes it


def initial_positions(
    path: ArcLengthPath, n_agents: int, *, spacing: float, z0: float
) -> np.ndarray:
    """Leader at the path's start, followers evenly on a circle of radius `spacing` around it.

    The first follower sits behind the leader (against the path direction), so the swarm starts
    as a compact group; (N, 3) m.
    """
    start, heading = path.start, path.heading(0.0)
    back = np.arctan2(-heading[1], -heading[0])
    angles = back + 2 * np.pi * np.arange(n_agents - 1) / max(n_agents - 1, 1)
    xy = np.vstack([start, start + spacing * np.column_stack([np.cos(angles), np.sin(angles)])])
    return np.column_stack([xy, np.full(n_agents, z0)])


def check_geometry(sc: SwarmPathScenario) -> tuple[ArcLengthPath, np.ndarray]:
    """The path and the start positions, after checking both lie inside the area."""
    path = check_path(sc)
    pos0 = initial_positions(
        path, sc.swarm.n_agents, spacing=sc.swarm.initial_spacing_m, z0=sc.swarm.initial_altitude_m
    )
    if not inside_area(pos0[:, :2], area_polygon(sc)).all():
        raise ConfigError(
            "swarm.initial_spacing_m: followers would start outside the area; "
            "reduce it or move the path's start inside"
        )
    check_start_separation(
        pos0, 2 * sc.nmpc.r_safe_m, "swarm.initial_spacing_m", "raise it or use fewer agents"
    )
    require_backend(sc.nmpc.backend)
    return path, pos0


def build_swarm_mission(sc: SwarmPathScenario) -> Mission:
    """Wire a ch. 4 mission from its scenario; raises ConfigError for geometric misfits. It
    ends when the leader has reached the path's end (within `GOAL_TOLERANCE_M`)."""
    path, pos0 = check_geometry(sc)
    reference = PathReference(path, sc.path_speed_mps, sc.simulation.ts_s, sc.nmpc.np)

    def stop(k: int, states: np.ndarray, info: list[dict]) -> bool:
        return info[0]["at_end"] and np.linalg.norm(states[0, :2] - path.end) <= GOAL_TOLERANCE_M

    def path_fields(trace) -> dict[str, np.ndarray]:
        """The leader's reference at every sample, and the path sampled for plots."""
        leader = trace.agent_info[0]
        return {
            "path_ref": np.vstack([path.point(0.0), leader.get("path_point", np.zeros((0, 2)))]),
            "path_xy": path.xy[np.linspace(0, len(path.xy) - 1, 1000).astype(int)],
        }

    return leader_follower_mission(
        sc, reference=reference, start=pos0, stop=stop, result=LeaderFollowerResult,
        fields=path_fields,
    )  # fmt: skip
