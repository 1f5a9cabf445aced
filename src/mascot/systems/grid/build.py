"""Turn a validated grid scenario (thesis ch. 7) into a wired `GridMission`.

Geometric checks (a path that leaves the area) raise `ConfigError` naming the key. The bandwidth
field comes from `seed` exactly as for ch. 4, so both strategies can fly over the same one; the
random start positions come from an independent child of the same seed.
"""

from __future__ import annotations

import numpy as np

from mascot.planners.grid_formation import GridLayout
from mascot.planners.rendezvous import assign_cells, random_start
from mascot.scenarios.build import build_field, check_path, check_start_separation
from mascot.systems.grid.mission import GridMission
from mascot.systems.grid.schema import SwarmGridScenario

__all__ = ["build_grid_mission", "check_grid"]


def check_grid(sc: SwarmGridScenario) -> None:
    """Every check beyond the schema: the path lies in the area, a random start can be drawn
    in its box, and the grid's agents start at least 2 r_safe apart (a random start keeps its
    own separation, checked by the schema)."""
    mission = build_grid_mission(sc)  # draws the random start, refused if it cannot be
    if sc.grid.start == "grid":
        check_start_separation(
            mission.grid_at_start(), 2 * sc.grid.r_safe_m, "grid.gamma_m",
            "lower it or start higher (grid.initial_altitude_m)",
        )  # fmt: skip


def build_grid_mission(sc: SwarmGridScenario) -> GridMission:
    g = sc.grid
    mission = GridMission(
        layout=GridLayout.from_cells(g.cells),
        path=check_path(sc),
        path_speed=sc.path_speed_mps,
        field=build_field(sc),
        b_range=(sc.bandwidth.min_kbps, sc.bandwidth.max_kbps),
        z_range=(sc.altitude.z_min_m, sc.altitude.z_max_m),
        z0=g.initial_altitude_m,
        kp=g.kp,
        kd=g.kd,
        m=g.m_mps,
        gamma=g.gamma_m,
        corner_rule=g.corner_rule,
        ts=sc.simulation.ts_s,
        max_time=sc.simulation.max_time_s,
        aperture_deg=sc.camera.aperture_deg,
        r_safe=g.r_safe_m,
        area_vertices=sc.area.vertices_array,
        rendezvous_speed=g.rendezvous_speed_mps,
        rendezvous_tolerance=g.rendezvous_tolerance_m,
    )
    if g.start == "random":
        rng = np.random.default_rng(np.random.SeedSequence(sc.seed).spawn(1)[0])
        starts = random_start(
            rng,
            mission.path.start,
            mission.layout.n_agents,
            box_m=g.start_box_m,
            min_separation_m=g.start_min_separation_m,
        )
        mission.rendezvous_start = starts[assign_cells(starts, mission.grid_at_start())]
    mission.agents = mission.make_agents()
    return mission
