"""The boustrophedon baseline of the ch. 5 coverage mission (`systems.online_planner.baseline`):
the same swarm (agents, NMPC, formation, start) on fixed lanes, flown and measured by the ch. 5
mission code."""

import functools
import tempfile
from pathlib import Path

import numpy as np
import pytest
import shapely

from mascot.metrics.coverage import min_pairwise_distance
from mascot.run.scenarios import load_scenario
from mascot.systems.online_planner.build import build_coverage_mission
from mascot.systems.online_planner.metrics import coverage_metrics

RECTANGLE = [[0, 0], [60, 0], [60, 90], [0, 90]]
PENTAGON = [[0, 0], [80, 0], [95, 40], [40, 70], [-10, 40]]


def scenario(tmp_path, vertices, *overrides: str):
    path = tmp_path / "baseline.toml"
    path.write_text(
        'kind = "swarm"\nstrategy = "online_planner"\nseed = 3\n'
        f"[area]\nvertices = {vertices}\n"
        '[planner]\nkind = "boustrophedon"\n'
        "[swarm]\nn_agents = 3\n"
    )
    return load_scenario(path, list(overrides))


def run(sc):
    """(the result, the metrics) of a mission."""
    result = build_coverage_mission(sc).run()
    metrics = coverage_metrics(result, transient_s=sc.metrics.transient_s, cell_m=sc.planner.cell_m,
                               risk_overlap=sc.recovery.enter_overlap,
                               image_width_px=sc.camera.image_width_px)  # fmt: skip
    return result, metrics


CASES = {
    "rectangle": (RECTANGLE, ()),
    "pentagon": (PENTAGON, ()),
    "pentagon_n4_at_z_min": (PENTAGON, ("swarm.n_agents=4", 'planner.baseline_altitude="z_min"')),
}


@functools.cache
def flown(name: str):
    """(scenario, result, metrics) of case `name`, flown once per session."""
    vertices, overrides = CASES[name]
    sc = scenario(Path(tempfile.mkdtemp()), vertices, *overrides)
    return sc, *run(sc)


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_baseline_covers_the_area_from_inside_it(name):
    """>= 99 % of the area (the issue's goal), the mission ended by the plan, and the lanes
    inside the polygon: every reference point of the leader, and the leader itself, within it
    (zero tolerance)."""
    sc, r, m = flown(name)
    assert m["mission_complete"] and m["coverage_pct"] >= 99.0, m["coverage_pct"]
    polygon = sc.area.polygon
    assert shapely.contains_xy(polygon, r.path_ref[:, 0], r.path_ref[:, 1]).all()
    assert m["leader_outside_area_fraction"] == 0.0
    assert r.turning.any() and not r.turning.all()


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_baseline_keeps_the_safety_distance_and_the_velocity_bounds(name):
    """Eq. (4.5) with zero tolerance, turns included; the velocity bounds (4.6), exactly."""
    sc, r, _ = flown(name)
    nm = sc.nmpc
    d = min_pairwise_distance(r)
    assert d.min() >= 2 * nm.r_safe_m
    assert d[1:][r.turning].min() >= 2 * nm.r_safe_m
    assert np.abs(r.inputs[:, 0, :2]).max() <= nm.leader_uxy_max_mps
    assert np.abs(r.inputs[:, 1:, :2]).max() <= nm.follower_uxy_max_mps
    assert np.abs(r.inputs[:, :, 2]).max() <= nm.uz_max_mps


def test_at_z_min_the_swarm_flies_at_z_min():
    """`planner.baseline_altitude = "z_min"`: the leader at z_min (its altitude reference) within
    5 cm all along; the followers, whose reference is the leader's altitude but whose NMPC trades
    it against the footprint overlap (Eq. (4.15)), within the 0.5 m the altitude metric tolerates
    90 % of the time, and never below z_min (the bound of Eq. (4.6)). The ground sample
    distance, Eq. (3.1), is then about z_min's: 2 x 6 m x tan 45 deg / 1920 px = 0.625 cm."""
    sc, r, m = flown("pentagon_n4_at_z_min")
    z, z_min = r.positions[:, :, 2], sc.altitude.z_min_m
    np.testing.assert_allclose(z[:, 0], z_min, atol=0.05)
    assert np.mean(np.abs(z[:, 1:] - z_min) <= 0.5) >= 0.9
    assert z.min() >= z_min - 1e-9
    gsd = 100 * 2 * z_min * np.tan(np.deg2rad(sc.camera.aperture_deg) / 2) / 1920
    assert m["ground_sample_distance_cm"]["mean"] == pytest.approx(gsd, rel=0.02)


def test_lane_altitudes_follow_the_bandwidth_and_the_mean_one_flies_above_it(tmp_path):
    """Sec. 5.6.3 Case 2 (maximum bandwidth over the upper half, minimum over the lower one).
    `"lane"`: each lane at the lowest altitude its band's bandwidth supports, so the swarm flies
    high over the upper half and at z_min over the lower one, and rarely above what its bandwidth
    supports. `"mean"`: one altitude, too high over the lower half: above it far more often."""
    lane_sc = scenario(tmp_path, RECTANGLE, 'bandwidth.kind="horizontal"')
    r, m = run(lane_sc)
    z = r.positions[:, 0, 2]
    y = r.positions[:, 0, 1]
    alt = lane_sc.altitude
    assert m["coverage_pct"] >= 99.0
    assert z[y > 60.0].max() > alt.z_min_m + 5.0  # high in the upper half
    assert np.median(z[y < 30.0]) < alt.z_min_m + 0.5  # at z_min in the lower half
    mean_sc = scenario(tmp_path, RECTANGLE, 'bandwidth.kind="horizontal"',
                       'planner.baseline_altitude="mean"')  # fmt: skip
    _, m_mean = run(mean_sc)
    above_lane = np.mean(m["above_supported_altitude_fraction"])
    above_mean = np.mean(m_mean["above_supported_altitude_fraction"])
    assert above_mean > 0.2 and above_lane < above_mean / 4, (above_lane, above_mean)
