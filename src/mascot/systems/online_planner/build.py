"""Wiring of a ch. 5 mission from its scenario: the leader-follower swarm
(`swarm.leader_follower`), the leader's reference given by the online planner instead of a
path (or, `planner.kind = "boustrophedon"`, by the baseline's lanes); it ends when the
reference reports done. Geometric misfits raise `ConfigError` naming the key."""

from __future__ import annotations

import numpy as np
import shapely

from mascot.controllers.mpc import require_backend
from mascot.errors import ConfigError
from mascot.metrics.coverage_grid import CoverageGrid
from mascot.planners.online_coverage import ConvexArea, OnlineCoveragePlanner, PlannerSettings
from mascot.swarm.leader_follower.agents import FollowLeaderAltitude
from mascot.swarm.leader_follower.wiring import leader_follower_mission
from mascot.swarm.mission import Mission
from mascot.swarm.world import altitude_map, build_field, check_start_separation
from mascot.systems.online_planner.baseline import LaneReference, band_bandwidth, mean_bandwidth
from mascot.systems.online_planner.reference import PlannerReference
from mascot.systems.online_planner.result import CoverageResult, planner_fields
from mascot.systems.online_planner.schema import OnlineCoverageScenario, raster_margin_m

__all__ = ["build_coverage_mission", "check_scenario", "initial_positions", "planner_area"]


def planner_area(sc: OnlineCoverageScenario) -> ConvexArea:
    """The target area as the planner needs it (convex, lowest edge horizontal)."""
    try:
        return ConvexArea(sc.area.polygon)
    except ValueError as e:
        raise ConfigError(f"area.vertices: {e}") from None


def _tan_half(sc: OnlineCoverageScenario) -> float:
    return float(np.tan(np.deg2rad(sc.camera.aperture_deg) / 2))


def initial_positions(sc: OnlineCoverageScenario) -> np.ndarray:
    """(N, 3) m: the leader at the area's top-left vertex (or its top vertex, Sec. 5.5 (iii)),
    moved inside by its start footprint's half side; the followers on the nodes of a square
    lattice of side `swarm.initial_spacing_m` nearest to it inside the area."""
    area = sc.area.polygon
    z0 = sc.swarm.initial_altitude_m
    half = z0 * _tan_half(sc)
    inner = area.buffer(-half)
    if inner.is_empty or inner.area <= 0:
        raise ConfigError(
            f"area.vertices: the area ({area.area:.0f} m²) is smaller than one footprint at the "
            f"start altitude ({2 * half:.1f} m x {2 * half:.1f} m at swarm.initial_altitude_m = "
            f"{z0:g} m); enlarge the area or lower the start"
        )
    v = np.asarray(inner.exterior.coords)[:-1]
    top = v[v[:, 1] >= v[:, 1].max() - 1e-6]
    leader = top[np.argmin(top[:, 0])]
    s, n = sc.swarm.initial_spacing_m, sc.swarm.n_agents
    m = int(np.ceil(np.sqrt(n))) + 2
    i, j = np.meshgrid(np.arange(-m, m + 1), np.arange(-m, m + 1))
    offsets = s * np.column_stack([i.ravel(), j.ravel()]).astype(float)
    offsets = offsets[np.lexsort((offsets[:, 0], -offsets[:, 1], np.hypot(*offsets.T)))]
    nodes = leader + offsets[1:]  # nearest first (then higher, then leftmost)
    nodes = nodes[shapely.contains_xy(area, nodes[:, 0], nodes[:, 1])][: n - 1]
    if len(nodes) < n - 1:
        raise ConfigError(
            f"swarm.initial_spacing_m: {n} agents {s:g} m apart do not fit in the area near "
            "its top; reduce the spacing or the number of agents"
        )
    xy = np.vstack([leader, nodes])
    return np.column_stack([xy, np.full(n, z0)])


def check_scenario(sc: OnlineCoverageScenario) -> np.ndarray:
    """Every check beyond the schema; the start positions (the baseline's too)."""
    planner_area(sc)
    require_backend(sc.nmpc.backend)
    z_min_half = sc.altitude.z_min_m * _tan_half(sc)
    if sc.area.polygon.area < (2 * z_min_half) ** 2:
        raise ConfigError(
            f"area.vertices: the area ({sc.area.polygon.area:.0f} m²) is smaller than one "
            f"footprint at altitude.z_min_m ({(2 * z_min_half) ** 2:.0f} m²)"
        )
    pos0 = initial_positions(sc)
    check_start_separation(
        pos0, 2 * sc.nmpc.r_safe_m, "swarm.initial_spacing_m", "raise it or use fewer agents"
    )
    return pos0


def build_coverage_mission(sc: OnlineCoverageScenario) -> Mission:
    """Wire a ch. 5 mission from its scenario (`check_scenario`'s checks made first)."""
    pos0 = check_scenario(sc)
    area, pl, tan_half = planner_area(sc), sc.planner, _tan_half(sc)

    def stop(k: int, states: np.ndarray, info: list[dict]) -> bool:
        return bool(info[0]["done"])

    def fields(trace):
        return planner_fields(trace, pos0[0, :2])

    if pl.kind == "boustrophedon":
        field, polygon = build_field(sc), sc.area.polygon
        lanes = LaneReference(
            area,
            rows=band_bandwidth(field, polygon, pl.cell_m),
            altitude=altitude_map(sc),
            policy=pl.baseline_altitude,
            b_mean_kbps=mean_bandwidth(field, polygon, pl.cell_m),
            tan_half=tan_half,
            step=(pl.dx_max_m, pl.dy_max_m),
            l_thr_pct=pl.l_thr_pct,
            n_p=sc.nmpc.np,
            leader_margin_m=pl.leader_margin_m,
        )
        return leader_follower_mission(
            sc, reference=lanes, start=pos0, stop=stop, result=CoverageResult, fields=fields,
            altitudes=(lanes, FollowLeaderAltitude()),
        )  # fmt: skip
    settings = PlannerSettings(
        dx_max=pl.dx_max_m, dy_max=pl.dy_max_m, l_thr=pl.l_thr_pct, h_thr=pl.h_thr_pct,
        gamma=pl.gamma, rho=pl.rho, safedist=pl.safedist_m, turn_end=pl.turn_end,
        stay_inside=pl.stay_inside, leader_margin=pl.leader_margin_m, cleanup=pl.cleanup,
    )  # fmt: skip
    # The raster holds every footprint near the area (its size checked by `check_raster`).
    grid = CoverageGrid(area.polygon, cell_m=pl.cell_m, margin_m=raster_margin_m(sc))
    reference = PlannerReference(
        OnlineCoveragePlanner(area, settings, grid), tan_half=tan_half, n_p=sc.nmpc.np
    )
    return leader_follower_mission(
        sc, reference=reference, start=pos0, stop=stop, result=CoverageResult, fields=fields
    )
