"""Closed-loop ch. 4 missions: invariants that must hold in every valid scenario."""

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from mascot.metrics.coverage import covered_region, min_pairwise_distance
from mascot.run.pipeline import simulate
from mascot.run.scenarios import load_scenario, parse_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.scenarios.loading import apply_overrides, read_toml
from mascot.swarm.leader_follower.result import LeaderFollowerResult
from mascot.swarm.world import build_path
from mascot.systems.path_nmpc.build import initial_positions

SINE = EXPERIMENTS_DIR / "ch4_sine_n5.toml"
SHIPPED_LEADER_SPEEDS = [0.7, 0.8, 0.95]  # m/s: the ch. 4 study's leader limits (Sec. 4.6)


def short(n: int, seconds: float, *extra: str):
    return simulate(
        load_scenario(SINE, [f"swarm.n_agents={n}", f"simulation.max_time_s={seconds}", *extra])
    )


def check_bounds(r, *, leader_uxy: float, n: int) -> None:
    """Input bounds (4.6), rate bound (4.7), altitude bounds (4.4) and the plant (4.1)."""
    u = r.inputs  # the agents saturate their commands: the bounds hold exactly
    assert np.all(np.abs(u[:, 0, :2]) <= leader_uxy)  # (4.6) leader
    assert np.all(np.abs(u[:, 1:, :2]) <= 1.0)  # (4.6) followers
    assert np.all(np.abs(u[:, :, 2]) <= 0.1)
    du = np.diff(np.concatenate([np.zeros((1, n, 3)), u]), axis=0)
    # (4.7): u_k - u_(k-1) of two saturated commands, to the round-off of that difference
    assert np.all(np.abs(du) <= 0.1 + 1e-15)
    z = r.positions[:, :, 2]
    assert np.all((z >= 4.0 - 1e-6) & (z <= 10.0 + 1e-6))  # (4.4)
    assert_allclose(np.diff(r.positions, axis=0), 0.1 * u, atol=1e-12)  # plant (4.1)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(2, 8),
    seed=st.integers(0, 10_000),
    path=st.sampled_from(["ch4_sine_n5", "ch4_road_n5", "ch4_semicircle_n5"]),
    speed=st.sampled_from(SHIPPED_LEADER_SPEEDS),
)
def test_invariants_hold_on_random_missions(n, seed, path, speed):
    """The bounds, no solver failure, and the safety distance 2 R_safe (4.5) with zero
    tolerance, at every shipped leader speed (the safety filter's guarantee)."""
    sc = load_scenario(
        EXPERIMENTS_DIR / f"{path}.toml",
        [
            f"swarm.n_agents={n}",
            f"seed={seed}",
            "simulation.max_time_s=40",
            f"nmpc.leader_uxy_max_mps={speed}",
        ],
    )
    r = simulate(sc).result
    check_bounds(r, leader_uxy=speed, n=n)
    assert min_pairwise_distance(r).min() >= 2 * sc.nmpc.r_safe_m
    assert r.solver_failed.sum() == 0


def test_a_follower_ahead_of_a_fast_leader_is_kept_clear_and_the_mission_completes():
    """N = 3 starts one follower on the path 6 m ahead of the leader. With the leader at
    0.95 m/s the thesis' design (no filter) runs into it, below 2 R_safe (hypothesis found
    this case); with the filter the follower is never closer than 4 m and the mission ends."""
    sets = ["seed=0", "nmpc.leader_uxy_max_mps=0.95"]
    road = EXPERIMENTS_DIR / "ch4_road_n3.toml"
    ahead = load_scenario(road, sets)
    pos0 = initial_positions(build_path(ahead.path), 3, spacing=6.0, z0=6.0)
    heading = build_path(ahead.path).heading(0.0)
    assert (pos0[2, :2] - pos0[0, :2]) @ heading == pytest.approx(6.0)  # the follower ahead
    unfiltered = simulate(
        load_scenario(road, [*sets, "simulation.max_time_s=40", "safety.filter=false"])
    )
    assert unfiltered.metrics["min_distance_m"] < 4.0
    out = simulate(ahead)
    assert out.metrics["mission_complete"]
    assert out.metrics["min_distance_m"] >= 4.0
    check_bounds(out.result, leader_uxy=0.95, n=3)


def test_rti_closed_loop_matches_exact_on_a_short_mission():
    """RTI (one QP per sample) stays within 10 cm of the converged IPOPT closed loop.

    10 cm is 5 % of R_safe; over longer missions the two loops can pick different (equally
    good) places around the leader, see docs/results.md.
    """
    rti = short(3, 30, 'nmpc.backend="rti"').result
    exact = short(3, 30, 'nmpc.backend="exact"').result
    assert rti.positions.shape == exact.positions.shape
    assert np.max(np.linalg.norm(rti.positions - exact.positions, axis=-1)) <= 0.10


def test_leader_tracks_the_path_and_recovery_freezes_progress():
    """Six agents on the sine path spend time in both states (about 16 % in recovery): the
    leader's reference advances 0.7 m/s x Ts per sample while tracking and holds still in
    recovery (J_1,S has no path term, Sec. 4.3)."""
    sets = ["swarm.n_agents=6", "simulation.max_time_s=150"]
    r = simulate(load_scenario(SINE, sets)).result
    assert r.recovery.any() and (~r.recovery).any()  # both states are exercised
    progress = np.linalg.norm(np.diff(r.path_ref, axis=0), axis=1)
    assert_allclose(progress[r.recovery], 0.0, atol=1e-12)  # J_1,S: the reference holds
    moving = progress[~r.recovery]
    assert_allclose(moving[moving > 0], 0.07, rtol=1e-3)  # 0.7 m/s along the path (chords)
    # Leader path error after the start-up (the reference starts moving at once): 10 cm.
    err = np.linalg.norm(r.positions[:, 0, :2] - r.path_ref, axis=1)
    assert np.median(err[100:]) <= 0.1


def test_result_round_trips_through_npz(tmp_path):
    r = short(3, 5).result
    r.save(tmp_path / "trace.npz")
    back = LeaderFollowerResult.read(tmp_path / "trace.npz")
    for name in ("positions", "inputs", "z_ref", "recovery", "path_ref", "bandwidth_grid"):
        assert_array_equal(getattr(back, name), getattr(r, name))
    assert back.ts_s == r.ts_s and back.mission_complete == r.mission_complete


def test_covered_area_grows_with_the_number_of_agents():
    """Table 4.2's trend on a 60 s segment of the sine mission (full study: slow tests)."""
    areas = [short(n, 60).metrics["covered_area_m2"] for n in (3, 6)]
    assert areas[1] > 1.1 * areas[0]


@pytest.mark.parametrize("n", [3, 6])
def test_mission_completes_without_failures(n):
    m = short(n, 400).metrics
    assert m["mission_complete"]
    assert m["solver_failures"] == 0
    assert m["min_distance_m"] >= m["safety_distance_m"]


def test_a_polygon_area_holds_the_mission_and_clips_its_covered_area():
    """A pentagon around the sine path (given clockwise) whose slanted upper edge cuts into
    the first 20 s of coverage: the run goes through, the trace carries the pentagon
    counter-clockwise and the covered area in the target is the union clipped to the
    pentagon, below the union clipped to its bounding box."""
    pentagon = [(12.0, 30.0), (100.0, 10.0), (150.0, 40.0), (150.0, 80.0), (12.0, 68.0)]
    data = read_toml(SINE)
    data["area"] = {"vertices": [list(v) for v in pentagon[::-1]]}
    sets = ["swarm.n_agents=3", "simulation.max_time_s=20"]
    out = simulate(parse_scenario(apply_overrides(data, sets)))
    target = shapely.Polygon(pentagon)
    assert out.result.area_polygon.equals(target) and out.result.area_polygon.exterior.is_ccw
    covered = covered_region(out.result)
    clipped = covered.intersection(target).area
    assert out.metrics["target_area_m2"] == pytest.approx(target.area)
    assert out.metrics["covered_area_in_target_m2"] == pytest.approx(clipped, rel=1e-12)
    assert clipped < covered.intersection(shapely.box(*target.bounds)).area
