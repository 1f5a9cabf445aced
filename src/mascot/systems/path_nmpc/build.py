"""Wiring of a ch. 4 mission from its scenario: the agents, their NMPCs and safety filters."""

from __future__ import annotations

import numpy as np

from mascot.communication.graphs import actuation_graph
from mascot.controllers.coverage_nmpc import (
    FOLLOWER_WEIGHT_NAMES,
    LEADER_WEIGHT_NAMES,
    AgentLimits,
    CoverageNmpc,
)
from mascot.controllers.safety_filter import SafetyFilter
from mascot.errors import ConfigError
from mascot.models.dynamics import SingleIntegrator
from mascot.planners.paths import ArcLengthPath
from mascot.scenarios.build import (
    area_polygon,
    build_field,
    check_path,
    check_start_separation,
    inside_area,
)
from mascot.systems.path_nmpc.agents import (
    CoverageAgent,
    FollowerAgent,
    LeaderAgent,
    LeaderReference,
    PathReference,
)
from mascot.systems.path_nmpc.mission import SwarmMission
from mascot.systems.path_nmpc.schema import SwarmPathScenario

__all__ = [
    "build_swarm_mission",
    "check_geometry",
    "initial_positions",
    "leader_follower_agents",
]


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
    return path, pos0


def leader_follower_agents(
    sc, model: SingleIntegrator, reference: LeaderReference
) -> tuple[list[CoverageAgent], np.ndarray]:
    """The agents of a leader-follower swarm (ch. 4, and ch. 5 with another `reference`) and
    the actuation graph's edges (E, 2), from the scenario's nmpc, swarm, camera, altitude,
    bandwidth, recovery and safety sections. `nmpc.du_max_mps` None means no (4.7) rows
    (Sec. 5.2); the safety filter then brakes within one sample."""
    n = sc.swarm.n_agents
    nm, tan_half = sc.nmpc, float(np.tan(np.deg2rad(sc.camera.aperture_deg) / 2))
    z_min, z_max = sc.altitude.z_min_m, sc.altitude.z_max_m
    du_max = np.inf if nm.du_max_mps is None else nm.du_max_mps

    def limits(uxy: float) -> AgentLimits:
        return AgentLimits(
            uxy_max=uxy, uz_max=nm.uz_max_mps, du_max=du_max, z_min=z_min, z_max=z_max
        )

    controllers = [
        CoverageNmpc(
            index=i,
            n_agents=n,
            limits=limits(nm.leader_uxy_max_mps if i == 0 else nm.follower_uxy_max_mps),
            model=model,
            n_p=nm.np,
            n_c=nm.nc,
            r_overlap=nm.r_overlap,
            r_safe=nm.r_safe_m + nm.collision_margin_m / 2,
            tan_half_aperture=tan_half,
            smooth_eps=nm.smooth_eps_m,
            collision_penalty=nm.collision_penalty,
            backend=nm.backend,
        )
        for i in range(n)
    ]
    adjacency = actuation_graph(n, kind=sc.swarm.actuation_graph)
    weights = {
        f"{role}_{state}": np.array(
            [getattr(getattr(nm.weights, f"{role}_{state}"), name, 0.0) for name in names]
        )
        for role, names in (("leader", LEADER_WEIGHT_NAMES), ("follower", FOLLOWER_WEIGHT_NAMES))
        for state in ("tracking", "recovery")
    }  # a weight a cost does not have (w_p in J_1,S, w_f in J_i,T, ...) is 0
    b_range = (sc.bandwidth.min_kbps, sc.bandwidth.max_kbps)
    # Without (4.7) an agent can stop within one sample, and the filter brakes at once.
    brake = du_max if np.isfinite(du_max) else 2 * nm.follower_uxy_max_mps
    safety = (
        SafetyFilter(distance=2 * nm.r_safe_m, du_max=brake, ts=sc.simulation.ts_s)
        if sc.safety.filter
        else None
    )
    shared = dict(b_range=b_range, z_range=(z_min, z_max), safety=safety)

    def role(name: str) -> dict[str, np.ndarray]:
        return {state: weights[f"{name}_{state}"] for state in ("tracking", "recovery")}

    agents = [
        LeaderAgent(
            n,
            controllers[0],
            role("leader"),
            reference=reference,
            enter_ratio=1.0 - sc.recovery.enter_overlap,
            exit_ratio=1.0 - sc.recovery.exit_overlap,
            stall_steps=None
            if sc.recovery.stall_s is None
            else max(1, round(sc.recovery.stall_s / sc.simulation.ts_s)),
            **shared,
        )
    ] + [
        FollowerAgent(
            i,
            n,
            controllers[i],
            role("follower"),
            neighbours=np.flatnonzero(adjacency[i]),
            tan_half=tan_half,
            **shared,
        )
        for i in range(1, n)
    ]
    return agents, np.argwhere(np.triu(adjacency) > 0)


def build_swarm_mission(sc: SwarmPathScenario) -> SwarmMission:
    """Wire a ch. 4 mission from its scenario; raises ConfigError for geometric misfits."""
    path, pos0 = check_geometry(sc)
    nm = sc.nmpc
    model = SingleIntegrator(sc.simulation.ts_s)  # the plant and every NMPC's prediction
    reference = PathReference(path, sc.path_speed_mps, sc.simulation.ts_s, nm.np)
    agents, edges = leader_follower_agents(sc, model, reference)
    b_range = (sc.bandwidth.min_kbps, sc.bandwidth.max_kbps)
    z_min, z_max = sc.altitude.z_min_m, sc.altitude.z_max_m
    return SwarmMission(
        agents=agents,
        model=model,
        path=path,
        field=build_field(sc),
        initial_positions=pos0,
        actuation_edges=edges,
        b_range=b_range,
        z_range=(z_min, z_max),
        max_time=sc.simulation.max_time_s,
        aperture_deg=sc.camera.aperture_deg,
        r_safe=nm.r_safe_m,
        area_vertices=sc.area.vertices_array,
    )
