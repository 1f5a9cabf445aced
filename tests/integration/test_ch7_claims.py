"""The ch. 7 study of `mascot reproduce ch7 --quick` (slow: ~3 min): the claims over seeds."""

import pytest

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def study(run_study, tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce_ch7")
    return (*run_study("ch7", out, quick=True), out)


def test_no_detachment_at_the_shipped_speed_with_gamma_2(study):
    _, metrics, _ = study
    for s in (0, 1):
        m = metrics[f"blend_v0.3_seed{s}"]
        assert m["coverage_gap_time_s"] == 0 and m["mission_complete"]
        assert max(m["max_speed_mps"].values()) < m["velocity_bound_mps"]


def test_detachment_once_the_pursuit_lag_reaches_gamma(study):
    """At 0.5 m/s the predicted lag equals gamma = 2 m: the trailing agents detach."""
    _, metrics, _ = study
    for rule in ("blend", "thesis"):
        m = metrics[f"{rule}_v0.5_seed0"]
        assert m["predicted_pursuit_lag_m"] == pytest.approx(m["gamma_m"], rel=1e-6)
        assert m["coverage_gap_time_s"] > 0


def test_grid_covers_more_of_the_target_and_more_regularly_than_ch4(study):
    """Figs. 7.4.5 and 7.4.6, with either corner rule, counting only the target area."""
    summary, _, out = study
    nmpc = summary["strategies"]["NMPC (ch. 4)"]
    for label in ("grid (ch. 7)", "grid, thesis corner rule"):
        grid = summary["strategies"][label]
        for s in range(summary["seeds"]):
            assert grid["covered_area_in_target_m2"][s] > nmpc["covered_area_in_target_m2"][s]
            assert grid["circularity_mean"][s] > nmpc["circularity_mean"][s]
    assert (out / "coverage_comparison.png").is_file()


def test_every_run_keeps_the_safety_distance(study):
    """2 r_safe = 4 m with zero tolerance: grid missions, rendezvous and the NMPC comparison."""
    summary, metrics, _ = study
    for label, m in metrics.items():
        assert m["min_distance_m"] >= m["safety_distance_m"], label
        if m.get("rendezvous"):
            assert m["rendezvous"]["converged"], label
            assert m["rendezvous"]["min_distance_m"] >= m["safety_distance_m"], label
    assert summary["min_distance_m"] >= 4.0
