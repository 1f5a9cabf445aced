"""The ch. 7 study of `mascot reproduce ch7 --quick` (slow: ~2 min): the claims over seeds."""

import json

import pytest

from mascot.apps.reproduce import REPRODUCTIONS

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce_ch7")
    plan = REPRODUCTIONS["ch7"]
    runs = plan.runs(quick=True)
    report = plan.execute(runs, out, jobs=2)
    metrics = {p.stem: json.loads(p.read_text()) for p in (out / "runs").glob("*.json")}
    return metrics, report


def test_no_detachment_at_the_shipped_speed_with_gamma_2(study):
    metrics, _ = study
    for s in (0, 1):
        m = metrics[f"blend_v0.3_seed{s}"]
        assert m["coverage_gap_time_s"] == 0 and m["mission_complete"]
        assert max(m["max_speed_mps"].values()) < m["velocity_bound_mps"]


def test_detachment_once_the_pursuit_lag_reaches_gamma(study):
    """At 0.5 m/s the predicted lag equals gamma = 2 m: the trailing agents detach."""
    metrics, _ = study
    for rule in ("blend", "thesis"):
        m = metrics[f"{rule}_v0.5_seed0"]
        assert m["predicted_pursuit_lag_m"] == pytest.approx(m["gamma_m"], rel=1e-6)
        assert m["coverage_gap_time_s"] > 0


def test_grid_covers_more_and_more_regularly_than_ch4(study):
    metrics, report = study
    for s in (0, 1):
        grid, nmpc = (
            metrics[f"compare_ch7_grid_n9_seed{s}"],
            metrics[f"compare_ch4_sine_n5_seed{s}"],
        )
        assert grid["covered_area_m2"] > nmpc["covered_area_m2"]  # Fig. 7.4.5
        assert grid["circularity_mean"] > nmpc["circularity_mean"]  # Fig. 7.4.6
    assert (report.parent / "coverage_comparison.png").is_file()


def test_rendezvous_converges_and_keeps_the_safety_distance(study):
    metrics, _ = study
    for s in (0, 1):
        m = metrics[f"rendezvous_seed{s}"]
        assert m["rendezvous"]["converged"]
        assert m["rendezvous"]["min_distance_m"] >= m["safety_distance_m"]
