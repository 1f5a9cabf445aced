"""The fixed-altitude boustrophedon baseline of the ch. 5 coverage mission
(`systems.online_planner.baseline`), flown and measured by the ch. 5 mission code."""

import typing

import numpy as np
import pytest

from mascot.errors import ConfigError
from mascot.metrics.coverage import min_pairwise_distance
from mascot.run.scenarios import load_scenario
from mascot.swarm.schema import BandwidthConfig
from mascot.systems.online_planner.baseline import baseline_plan, build_baseline_mission
from mascot.systems.online_planner.metrics import coverage_metrics

RECTANGLE = [[0, 0], [60, 0], [60, 90], [0, 90]]  # 2-3 lanes of a line abreast of 3-4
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
    """(the baseline's plan, the result, the metrics) of a mission."""
    result = build_baseline_mission(sc).run()
    metrics = coverage_metrics(result, transient_s=sc.metrics.transient_s, cell_m=sc.planner.cell_m)
    return baseline_plan(sc), result, metrics


CASES = {
    "rectangle": (RECTANGLE, ()),
    "rectangle_n4": (RECTANGLE, ("swarm.n_agents=4",)),
    "pentagon": (PENTAGON, ()),
    "pentagon_n2_narrow": (PENTAGON, ("swarm.n_agents=2", "camera.aperture_deg=60")),
    # 2 R_b (1 - L_thr/100) < 2 R_safe < 2 R_b: the agents exactly 2 R_safe apart (6 lanes).
    "pentagon_at_the_safety_distance": (PENTAGON, ("camera.aperture_deg=25",)),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_baseline_covers_the_area_at_its_altitude_within_its_bounds(tmp_path, name):
    vertices, overrides = CASES[name]
    sc = scenario(tmp_path, vertices, *overrides)
    plan, r, m = run(sc)
    nm = sc.nmpc
    assert m["mission_complete"] and m["coverage_pct"] >= 99.0, m["coverage_pct"]
    assert sc.altitude.z_min_m <= plan.z_m <= sc.altitude.z_max_m
    assert np.all(np.abs(r.positions[-1, :, 2] - plan.z_m) <= 0.1)
    # Velocity bounds (4.6), exactly: the leader's, the followers', the vertical one.
    assert np.abs(r.inputs[:, 0, :2]).max() <= nm.leader_uxy_max_mps
    assert np.abs(r.inputs[:, 1:, :2]).max() <= nm.follower_uxy_max_mps
    assert np.abs(r.inputs[:, :, 2]).max() <= nm.uz_max_mps
    # Adjacent footprints overlap by L_thr percent of a side (unless 2 R_safe is larger).
    assert plan.spacing_m == pytest.approx(
        max(2 * plan.half_side_m * (1 - sc.planner.l_thr_pct / 100), 2 * nm.r_safe_m)
    )
    # The swarm climbs first, then sweeps: the leader tracks its reference exactly.
    np.testing.assert_allclose(r.positions[:, 0, :2], r.path_ref, atol=1e-9)
    assert r.turning.any() and not r.turning.all()
    assert m["turns"] == len(plan.lanes) - 1


@pytest.mark.parametrize("name", sorted(CASES))
def test_no_two_agents_come_closer_than_two_safety_radii_turns_included(tmp_path, name):
    vertices, overrides = CASES[name]
    sc = scenario(tmp_path, vertices, *overrides)
    plan, r, _ = run(sc)
    d = min_pairwise_distance(r)
    assert d.min() >= 2 * sc.nmpc.r_safe_m  # no tolerance
    assert d[1:][r.turning].min() >= 2 * sc.nmpc.r_safe_m  # while turning, in particular
    # The line abreast keeps its slots: every pair's offset is the plan's, all along.
    o = plan.offsets_m
    xy = r.positions[:, :, :2]
    np.testing.assert_allclose(xy[:, :, 0] - xy[:, :1, 0], 0.0, atol=1e-9)
    np.testing.assert_allclose(xy[:, :, 1] - xy[:, :1, 1], np.broadcast_to(o - o[0], xy.shape[:2]),
                               atol=1e-9)  # fmt: skip


def test_a_spacing_of_two_safety_radii_that_leaves_gaps_is_refused(tmp_path):
    sc = scenario(tmp_path, PENTAGON, "camera.aperture_deg=20")  # 2 R_b < 4 m = 2 R_safe
    with pytest.raises(ConfigError, match="nmpc.r_safe_m"):
        build_baseline_mission(sc)


def test_over_a_horizontal_profile_the_baseline_flies_above_the_supported_altitude(tmp_path):
    """Sec. 5.6.3 Case 2: maximum bandwidth over the upper half, minimum over the lower one.
    The baseline flies at the altitude of the mean, too high over the lower half."""
    kinds = typing.get_args(BandwidthConfig.model_fields["kind"].annotation)
    if "horizontal" not in kinds:
        pytest.skip("bandwidth.kind = 'horizontal' is not in the schema yet")
    sc = scenario(tmp_path, RECTANGLE, 'bandwidth.kind="horizontal"')
    plan, r, m = run(sc)
    assert m["coverage_pct"] >= 99.0
    assert sc.altitude.z_min_m + 1.0 < plan.z_m < sc.altitude.z_max_m - 1.0
    above = np.array(m["above_supported_altitude_fraction"])
    assert above.shape == (3,) and np.all(above > 0)
    # The lower half supports z_min only: there the baseline is above it, all the way.
    low = r.positions[:, :, 1] < 45.0 - 1.0
    assert np.all(r.z_ref[low] == sc.altitude.z_min_m)
    assert np.all(r.positions[:, :, 2][low] > r.z_ref[low] + 0.5)
