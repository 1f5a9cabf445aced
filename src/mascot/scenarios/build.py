"""Turn a validated scenario into wired objects (environment, path, controllers, mission).

Checks that need the geometry (a path that leaves the area, agents that start outside it) live
here and raise `ConfigError` naming the key.
"""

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
from mascot.environment.bandwidth import BandwidthField
from mascot.errors import ConfigError
from mascot.models.dynamics import SingleIntegrator
from mascot.planners.paths import ArcLengthPath, road_path, semicircle_path, sine_path
from mascot.scenarios.schema import RoadPath, SemicirclePath, SinePath, SwarmPathScenario
from mascot.simulation.swarm import SwarmMission
from mascot.systems.path_nmpc.agents import FollowerAgent, LeaderAgent

__all__ = [
    "area_bounds",
    "build_field",
    "build_path",
    "build_swarm_mission",
    "check_geometry",
    "check_path",
    "check_start_separation",
    "initial_positions",
]


def build_path(cfg: SinePath | SemicirclePath | RoadPath) -> ArcLengthPath:
    if isinstance(cfg, SinePath):
        return sine_path(
            x_start=cfg.x_start_m,
            x_end=cfg.x_end_m,
            y_center=cfg.y_center_m,
            amplitude=cfg.amplitude_m,
            periods=cfg.periods,
        )
    if isinstance(cfg, SemicirclePath):
        return semicircle_path(
            center_x=cfg.center_x_m, center_y=cfg.center_y_m, radius=cfg.radius_m
        )
    return road_path(waypoints=np.array(cfg.waypoints_m), corner_radius=cfg.corner_radius_m)


def area_bounds(sc) -> tuple[float, float, float, float]:
    """(xmin, ymin, xmax, ymax) m of a swarm scenario's target area."""
    return (0.0, 0.0, sc.area.width_m, sc.area.height_m)


def build_field(sc) -> BandwidthField:
    """The bandwidth field of a swarm scenario: drawn from `seed` alone, so scenarios of any
    strategy with the same seed, area and bandwidth keys fly over the same field."""
    return BandwidthField.uniform_random(
        area_bounds(sc),
        cell_m=sc.bandwidth.cell_m,
        b_min=sc.bandwidth.min_kbps,
        b_max=sc.bandwidth.max_kbps,
        rng=np.random.default_rng(sc.seed),
        interpolation=sc.bandwidth.interpolation,
    )


def check_path(sc) -> ArcLengthPath:
    """The scenario's path, after checking it lies inside the area."""
    path = build_path(sc.path)
    outside = ~_inside(path.xy, area_bounds(sc))
    if outside.any():
        x, y = path.xy[np.argmax(outside)]
        raise ConfigError(
            f"path: leaves the area [0, {sc.area.width_m}] x [0, {sc.area.height_m}] m "
            f"(at x={x:.1f}, y={y:.1f}); move the path or enlarge area.width_m/area.height_m"
        )
    return path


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


def _inside(xy: np.ndarray, bounds: tuple[float, float, float, float]) -> np.ndarray:
    xmin, ymin, xmax, ymax = bounds
    return (xy[:, 0] >= xmin) & (xy[:, 0] <= xmax) & (xy[:, 1] >= ymin) & (xy[:, 1] <= ymax)


def check_geometry(sc: SwarmPathScenario) -> tuple[ArcLengthPath, np.ndarray]:
    """The path and the start positions, after checking both lie inside the area."""
    bounds = area_bounds(sc)
    path = check_path(sc)
    pos0 = initial_positions(
        path, sc.swarm.n_agents, spacing=sc.swarm.initial_spacing_m, z0=sc.swarm.initial_altitude_m
    )
    if not _inside(pos0[:, :2], bounds).all():
        raise ConfigError(
            "swarm.initial_spacing_m: followers would start outside the area; "
            "reduce it or move the path's start inside"
        )
    check_start_separation(
        pos0, 2 * sc.nmpc.r_safe_m, "swarm.initial_spacing_m", "raise it or use fewer agents"
    )
    return path, pos0


def check_start_separation(pos0: np.ndarray, safety_m: float, key: str, remedy: str) -> None:
    """ConfigError naming `key` if two agents would start closer than the safety distance."""
    xy = pos0[:, :2]
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1) + np.diag(np.full(len(xy), np.inf))
    if d.min() < safety_m:
        raise ConfigError(
            f"{key}: two agents would start {d.min():.2f} m apart, closer than the safety "
            f"distance {safety_m:g} m (2 R_safe, Eq. (4.5)); {remedy}"
        )


def build_swarm_mission(sc: SwarmPathScenario) -> SwarmMission:
    """Wire a ch. 4 mission from its scenario; raises ConfigError for geometric misfits."""
    path, pos0 = check_geometry(sc)
    bounds = area_bounds(sc)
    n = sc.swarm.n_agents
    nm, tan_half = sc.nmpc, float(np.tan(np.deg2rad(sc.camera.aperture_deg) / 2))
    z_min, z_max = sc.altitude.z_min_m, sc.altitude.z_max_m

    def limits(uxy: float) -> AgentLimits:
        return AgentLimits(
            uxy_max=uxy, uz_max=nm.uz_max_mps, du_max=nm.du_max_mps, z_min=z_min, z_max=z_max
        )

    model = SingleIntegrator(sc.simulation.ts_s)  # the plant and every NMPC's prediction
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
    edges = np.argwhere(np.triu(adjacency) > 0)
    weights = {
        f"{role}_{state}": np.array(
            [getattr(getattr(nm.weights, f"{role}_{state}"), name, 0.0) for name in names]
        )
        for role, names in (("leader", LEADER_WEIGHT_NAMES), ("follower", FOLLOWER_WEIGHT_NAMES))
        for state in ("tracking", "recovery")
    }  # a weight a cost does not have (w_p in J_1,S, w_f in J_i,T, ...) is 0
    b_range = (sc.bandwidth.min_kbps, sc.bandwidth.max_kbps)
    safety = (
        SafetyFilter(distance=2 * nm.r_safe_m, du_max=nm.du_max_mps, ts=sc.simulation.ts_s)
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
            path=path,
            path_speed=sc.path_speed_mps,
            enter_ratio=1.0 - sc.recovery.enter_overlap,
            exit_ratio=1.0 - sc.recovery.exit_overlap,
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
        area_bounds=bounds,
    )
