"""Closed-loop ch. 4 missions: invariants that must hold in every valid scenario."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from mascot.apps.pipeline import simulate
from mascot.metrics.coverage import min_pairwise_distance
from mascot.scenarios.loading import load_scenario
from mascot.scenarios.registry import EXPERIMENTS_DIR
from mascot.simulation.results import SwarmResult

SINE = EXPERIMENTS_DIR / "ch4_sine_n5.toml"
# Collision tolerance: followers plan against neighbours' one-sample-old predictions, so (4.5)
# can be missed by a few centimetres (worst seen over the 55 runs of `mascot reproduce ch4`:
# 7 cm); 10 cm is 5 % of the 2 m safety radius.
COLLISION_TOL_M = 0.10


def short(n: int, seconds: float, *extra: str):
    return simulate(
        load_scenario(SINE, [f"swarm.n_agents={n}", f"simulation.max_time_s={seconds}", *extra])
    )


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n=st.integers(2, 6),
    seed=st.integers(0, 10_000),
    path=st.sampled_from(["ch4_sine_n5", "ch4_road_n5", "ch4_semicircle_n5"]),
    speed=st.sampled_from([0.6, 0.7, 0.95]),
)
def test_invariants_hold_on_random_missions(n, seed, path, speed):
    """Input bounds (4.6)/(4.7), altitude bounds (4.4), the plant (4.1), no solver failure;
    and (4.5) for the thesis' nominal leader speeds. With the leader at 0.95 m/s, (4.5) is not
    guaranteed by the thesis' design (Sec. 4.2: the leader ignores it; followers are 5 % faster,
    see 0.5 s ahead and need 1 s to reach full speed under (4.7)): hypothesis found a follower
    parked ahead on the path caught at 3.87 m (N = 3, seed 0, road), docs/thesis-notes.md."""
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
    u = r.inputs
    tol = 1e-6  # QP feasibility tolerance on bounds, m/s
    assert np.all(np.abs(u[:, 0, :2]) <= speed + tol)  # (4.6) leader
    assert np.all(np.abs(u[:, 1:, :2]) <= 1.0 + tol)  # (4.6) followers
    assert np.all(np.abs(u[:, :, 2]) <= 0.1 + tol)
    du = np.diff(np.concatenate([np.zeros((1, n, 3)), u]), axis=0)
    assert np.all(np.abs(du) <= 0.1 + tol)  # (4.7)
    z = r.positions[:, :, 2]
    assert np.all((z >= 4.0 - 1e-6) & (z <= 10.0 + 1e-6))  # (4.4)
    if speed <= 0.7:  # (4.5), 2 R_safe: see the note below for the leader at 0.95 m/s
        assert min_pairwise_distance(r)[1:].min() >= 4.0 - COLLISION_TOL_M
    assert_allclose(np.diff(r.positions, axis=0), 0.1 * u, atol=1e-12)  # plant (4.1)
    assert r.solver_failed.sum() == 0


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
    out = simulate(load_scenario(SINE, ["swarm.n_agents=6", "simulation.max_time_s=150"]))
    r = out.result
    # Leader path error after the start-up (the reference starts moving at once).
    err = np.linalg.norm(r.positions[:, 0, :2] - r.path_ref, axis=1)
    assert np.median(err[100:]) <= 0.1
    progress = np.linalg.norm(np.diff(r.path_ref, axis=0), axis=1)
    if r.recovery.any():
        assert_allclose(progress[r.recovery], 0.0, atol=1e-12)  # J_1,S: the reference holds
    assert np.all(progress[~r.recovery] <= 0.07 + 1e-9)


def test_result_round_trips_through_npz(tmp_path):
    r = short(3, 5).result
    r.save(tmp_path / "trace.npz")
    back = SwarmResult.read(tmp_path / "trace.npz")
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
    assert 0.0 < m["efficiency_eta"] <= 1.0
    assert m["time_in_recovery_s"] == pytest.approx((1 - m["efficiency_eta"]) * m["mission_time_s"])
