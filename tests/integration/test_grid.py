"""The grid formation of thesis ch. 7 end to end: the thesis' claims on the shipped scenario,
the rendezvous, the comparison with ch. 4, and bad input at the command line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mascot.errors import ConfigError
from mascot.metrics.coverage import min_pairwise_distance
from mascot.run.compare import load_comparison
from mascot.run.pipeline import simulate
from mascot.run.scenarios import load_scenario
from mascot.systems.grid.result import GridResult

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
GRID = EXPERIMENTS / "ch7_grid_n9.toml"
COMPARISON = EXPERIMENTS / "ch7_vs_ch4_n9.toml"
PATH_TOL_M = 0.5  # leader cross-track error: well inside the 12-30 m footprints
ZOH_TOL_M = 1e-12  # the double integrator is integrated exactly for a held input


@pytest.fixture(scope="module")
def shipped():
    return simulate(load_scenario(GRID))


def test_shipped_mission_meets_the_thesis_claims(shipped):
    r, m = shipped.result, shipped.metrics
    assert m["mission_complete"]
    assert m["coverage_gap_time_s"] == 0 and m["detachment_events"] == 0  # gamma = 2 (Sec. 7.4)
    for axis in "xyz":
        assert m["max_speed_mps"][axis] < r.m_mps  # the theorem's bound, |v| < M
    assert m["leader_path_error_rmse_m"] < PATH_TOL_M and m["leader_path_error_max_m"] < 1.0
    assert m["min_distance_m"] > m["safety_distance_m"]
    z = r.positions[r.mission_start :, :, 2]
    assert z.min() > 6.0 - 0.05 and z.max() < 15.0 + 0.05  # z^r in [6, 15] m, tracked (Fig 7.4.2)
    assert m["reference_tracking_rmse_m"]["z"] < 1.0
    assert 0 < m["circularity_min"] <= m["circularity_mean"] <= 1


def test_plant_is_the_double_integrator(shipped):
    r = shipped.result
    dt, p, v, u = r.ts_s, r.positions, r.velocities, r.inputs
    np.testing.assert_allclose(p[1:], p[:-1] + v[:-1] * dt + 0.5 * dt * dt * u, atol=ZOH_TOL_M)
    np.testing.assert_allclose(v[1:], v[:-1] + u * dt, atol=ZOH_TOL_M)


def test_trace_round_trips(shipped, tmp_path):
    shipped.result.save(tmp_path / "trace.npz")
    back = GridResult.read(tmp_path / "trace.npz")
    np.testing.assert_array_equal(back.positions, shipped.result.positions)
    assert back.mission_start == shipped.result.mission_start
    assert isinstance(back.mission_start, int) and back.mission_complete is True


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000))
def test_random_start_rendezvous_keeps_the_safety_distance(seed):
    sc = load_scenario(
        GRID,
        [f"seed={seed}", "grid.start=random", "simulation.max_time_s=20", "output.plots=false"],
    )
    out = simulate(sc)
    r, rv = out.result, out.metrics["rendezvous"]
    assert rv["converged"] and rv["time_s"] > 0 and rv["total_distance_m"] > 0
    assert min_pairwise_distance(r)[: r.mission_start + 1].min() >= 2 * r.r_safe_m
    assert rv["min_distance_m"] >= out.metrics["safety_distance_m"]
    assert np.abs(r.velocities).max() < r.m_mps
    # it ends in the grid: within the tolerance of the cells around the path's start
    assert out.metrics["coverage_gap_time_s"] == 0


def test_any_admissible_grid_runs():
    cells = "[[0,0],[0,1],[0,-1],[1,0],[-1,0],[1,1],[0,2]]"
    out = simulate(load_scenario(GRID, [f"grid.cells={cells}", "simulation.max_time_s=30"]))
    assert out.metrics["n_agents"] == 7 and out.metrics["coverage_gap_time_s"] == 0


def test_a_one_cell_grid_is_a_valid_dull_swarm(mascot, tmp_path):
    """The leader alone: it flies its path; with no pair of agents there is no distance
    (null) and no gap; the plots are drawn."""
    proc = mascot("run", GRID, "--out", tmp_path / "one", "--quiet",
                  "--set", "grid.cells=[[0,0]]", "--set", "simulation.max_time_s=20",
                  cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    m = json.loads((tmp_path / "one" / "metrics.json").read_text())
    assert m["n_agents"] == 1 and m["min_distance_m"] is None
    assert m["coverage_gap_time_s"] == 0 and m["circularity_min"] > 0
    assert m["leader_path_error_max_m"] < PATH_TOL_M
    assert (tmp_path / "one" / "coverage_trajectories.png").is_file()


def test_grid_beats_ch4_on_the_same_ground(mascot, tmp_path):
    """Figs. 7.4.5 and 7.4.6 over the thesis' 200 s: larger area, higher mean circularity."""
    out = tmp_path / "cmp"
    proc = mascot(
        "compare",
        COMPARISON,
        "--out",
        out,
        "--set",
        "simulation.max_time_s=200",
        "--quiet",
        cwd=tmp_path,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    table = json.loads((out / "comparison.json").read_text())
    nmpc = table["NMPC (ch. 4)"]
    for label in ("grid (ch. 7)", "grid, thesis corner rule"):  # our corner rule and the thesis'
        grid = table[label]
        assert grid["covered_area_in_target_m2"] > nmpc["covered_area_in_target_m2"]
        assert grid["circularity_mean"] > nmpc["circularity_mean"]
    for name in ("coverage_comparison.png", "circularity_comparison.png", "report.md"):
        assert (out / name).is_file()
    assert (out / "grid_ch_7" / "metrics.json").is_file()
    assert (out / "grid_thesis_corner_rule" / "metrics.json").is_file()
    assert (out / "nmpc_ch_4" / "trace.npz").is_file()
    assert "covered_area_in_target_m2" in (out / "report.md").read_text()


def test_comparison_overrides_go_to_the_runs_that_have_the_key():
    cmp = load_comparison(COMPARISON, ["grid.gamma_m=1.5", "nmpc.r_overlap=0.3", "seed=7"])
    (_, grid), (_, thesis_rule), (_, nmpc) = cmp.scenarios
    assert grid.grid.gamma_m == thesis_rule.grid.gamma_m == 1.5
    assert thesis_rule.grid.corner_rule == "thesis"  # its own `set`, kept under the --set
    assert nmpc.nmpc.r_overlap == 0.3
    assert grid.seed == thesis_rule.seed == nmpc.seed == 7
    with pytest.raises(ConfigError, match="--set nosuch.key=1: no run"):
        load_comparison(COMPARISON, ["nosuch.key=1"])


def test_comparison_refuses_different_ground(tmp_path):
    text = COMPARISON.read_text().replace(
        '"path.speed_mps=0.3",', '"path.speed_mps=0.3", "bandwidth.cell_m=10",'
    )
    (tmp_path / "c.toml").write_text(text.replace('scenario = "', f'scenario = "{EXPERIMENTS}/'))
    with pytest.raises(ConfigError, match="same: bandwidth differs"):
        load_comparison(tmp_path / "c.toml")


def test_validate_names_the_missing_neighbour(mascot, tmp_path):
    proc = mascot("validate", GRID, "--set", "grid.cells=[[0,0],[0,-1],[1,-1]]", cwd=tmp_path)
    assert proc.returncode == 2 and "missing (1, 0)" in proc.stderr and "rule 3" in proc.stderr


def test_run_folder_has_the_figures(mascot, tmp_path):
    out = tmp_path / "run"
    proc = mascot(
        "run", GRID, "--out", out, "--quiet", "--set", 'grid.start="random"',
        "--set", "simulation.max_time_s=20", cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    for name in (
        "coverage_trajectories.png",  # Fig. 7.4.1
        "altitude_tracking.png",  # 7.4.2
        "control_inputs.png",  # 7.4.3
        "leader_velocity.png",  # 7.4.4
        "circularity.png",
        "rendezvous.png",
        "metrics.json",
        "trace.npz",
        "scenario.resolved.toml",
    ):
        assert (out / name).is_file(), name
    again = load_scenario(out / "scenario.resolved.toml")
    assert again.grid.start == "random" and again.simulation.max_time_s == 20
