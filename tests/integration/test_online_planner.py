"""The ch. 5 mission closed loop: a small rectangle covered by the online planner, and what
must always hold (bounds, safety distance, coverage bookkeeping, the agent boundary)."""

import numpy as np
import pytest
import shapely

from mascot.metrics.coverage_grid import CoverageGrid
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.systems.online_planner.build import build_coverage_mission
from mascot.systems.online_planner.metrics import coverage_metrics

# A 60 x 40 m rectangle: two or three lanes for three drones, about 3 minutes simulated.
SMALL = ["area.vertices=[[0,0],[60,0],[60,40],[0,40]]"]


def _scenario(sets=()):
    return load_scenario(EXPERIMENTS_DIR / "ch5_rect_n3.toml", [*SMALL, *sets])


@pytest.fixture(scope="module")
def flown():
    sc = _scenario()
    mission = build_coverage_mission(sc)
    result = mission.run()
    return (
        sc,
        mission,
        result,
        coverage_metrics(
            result, transient_s=60, risk_overlap=0.25, cell_m=0.25, image_width_px=1920
        ),
    )


def test_the_swarm_covers_the_area_and_the_mission_ends(flown):
    sc, _, result, m = flown
    assert result.mission_complete and m["mission_time_s"] < sc.simulation.max_time_s
    assert m["coverage_pct"] >= 97.0
    assert m["turns"] >= 1


def test_every_agent_keeps_its_bounds_and_the_safety_distance(flown):
    """Zero tolerance: the altitude band (5.3), the input bounds (5.5) and 2 R_safe (5.4)."""
    sc, _, result, m = flown
    nm, z = sc.nmpc, result.positions[:, :, 2]
    assert z.min() >= sc.altitude.z_min_m and z.max() <= sc.altitude.z_max_m
    u = np.abs(result.inputs)
    assert u[:, 0, :2].max() <= nm.leader_uxy_max_mps
    assert u[:, 1:, :2].max() <= nm.follower_uxy_max_mps
    assert u[:, :, 2].max() <= nm.uz_max_mps
    assert m["min_distance_m"] >= 2 * nm.r_safe_m


def test_the_coverage_bookkeeping_equals_a_direct_union(flown):
    """The leader's raster (what its planner believed, from the reported footprints) and the
    metric's (recounted from the trace) against shapely's union of every sampled footprint,
    within 0.5 % of the area (the issue's bound on the raster's sampling error)."""
    _, mission, result, m = flown
    area = result.area_polygon
    half = result.half_sides
    boxes = shapely.box(
        result.positions[..., 0] - half, result.positions[..., 1] - half,
        result.positions[..., 0] + half, result.positions[..., 1] + half,
    ).ravel()  # fmt: skip
    exact = shapely.union_all(boxes).intersection(area).area / area.area
    believed = mission.agents[0].reference.planner.grid.coverage_fraction
    assert abs(believed - exact) <= 0.005
    assert abs(m["coverage_pct"] / 100 - exact) <= 0.005


def test_a_mission_is_deterministic(flown):
    _, _, result, _ = flown
    again = build_coverage_mission(_scenario(["simulation.max_time_s=30"])).run()
    k = len(again.time)
    np.testing.assert_array_equal(again.positions, result.positions[:k])


def test_the_grid_reset_lets_a_mission_run_twice():
    """A second run of the same mission object starts from an empty raster. (Its positions
    agree to round-off, 1e-9 m: the QP solver's workspace is reused, not rebuilt.)"""
    mission = build_coverage_mission(_scenario(["simulation.max_time_s=20"]))
    a = mission.run()
    first = mission.agents[0].reference.planner.grid.coverage_fraction
    b = mission.run()
    assert mission.agents[0].reference.planner.grid.coverage_fraction == pytest.approx(first)
    np.testing.assert_allclose(a.positions, b.positions, rtol=0, atol=1e-9)


def test_the_coverage_raster_is_flat_in_cost():
    """Bookkeeping does not grow with the mission: a raster's arrays are allocated once."""
    grid = CoverageGrid(shapely.box(0, 0, 100, 60), cell_m=0.25, margin_m=30)
    before = grid.first_step.nbytes
    for k in range(2000):
        grid.add_squares(k, np.array([[k * 0.05 % 100, 30.0]]), np.array([10.0]))
    assert grid.first_step.nbytes == before


def test_a_polygon_area_is_covered(tmp_path):
    """Any convex polygon with a horizontal lowest edge (Sec. 5.5), here a trapezoid."""
    sc = _scenario(["area.vertices=[[0,0],[60,0],[50,35],[10,35]]"])
    result = build_coverage_mission(sc).run()
    m = coverage_metrics(
        result, transient_s=60, risk_overlap=0.25, cell_m=0.25, image_width_px=1920
    )
    assert result.mission_complete and m["coverage_pct"] >= 97.0
    assert m["min_distance_m"] >= 2 * sc.nmpc.r_safe_m


def test_a_partial_weights_table_keeps_table_5_1_for_the_rest(tmp_path):
    f = tmp_path / "partial.toml"
    f.write_text(
        'kind = "swarm"\nstrategy = "online_planner"\n[nmpc.weights.leader_tracking]\nw_p = 3.0\n'
    )
    w = load_scenario(f).nmpc.weights
    assert (w.leader_tracking.w_p, w.leader_tracking.w_z) == (3.0, 2.0)  # Table 5.1's w_z
    assert (w.follower_recovery.w_l, w.follower_recovery.w_f) == (3.0, 1.0)
