"""The ch. 6 study of `mascot reproduce ch6 --quick` (slow: 111 runs, 33 min on 2 cores with
the test suite running beside it): the thesis' trends over eps, N and protocols, and the
safety bound in every run."""

import numpy as np
import pytest

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def study(run_study, tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce_ch6")
    return (*run_study("ch6", out, quick=True), out)


def mean(point, key):
    return float(np.mean(point[key]))


def test_rho_falls_steeply_with_eps_in_every_experiment(study):
    """Fig. 6.6.3: from 1 at eps = 0 to a fraction at 0.3, never rising along the way."""
    summary, _, _ = study
    for x in "ABC":
        by_eps = summary["points"][x]["5"]
        rho = [mean(p, "rho") for p in by_eps.values()]
        assert rho[0] == 1.0
        assert all(b <= a + 1e-9 for a, b in zip(rho, rho[1:], strict=False))
        assert rho[-1] < 0.3


def test_formation_rmse_stays_near_the_time_triggered_baseline(study):
    """Fig. 6.6.4: at the recommended eps = 0.05 the RMSE is within 5 % of the baseline (the
    thesis: +2.8 to +4.1 %); it grows with eps but stays within 40 % at eps = 0.3."""
    summary, _, _ = study
    for x in "ABC":
        by_eps = summary["points"][x]["5"]
        base = mean(by_eps["0.00"], "rmse_m")
        assert mean(by_eps["0.05"], "rmse_m") <= 1.05 * base
        assert mean(by_eps["0.30"], "rmse_m") <= 1.40 * base


def test_the_event_trigger_beats_periodic_broadcasts_at_a_comparable_rate(study):
    """Fig. 6.6.6: against the periodic broadcast of the nearest rate, the event trigger at
    eps = 0.05 has the lower formation error (thesis: 0.14 m against 0.24 m), on A and B."""
    summary, _, _ = study
    for x in ("A", "B"):
        et = summary["points"][x]["5"]["0.05"]
        by_k = summary["periodic"][x]
        k = min(by_k, key=lambda k: abs(mean(by_k[k], "rho") - mean(et, "rho")))
        assert mean(et, "rmse_m") < mean(by_k[k], "rmse_m"), (x, k)


def test_with_dead_reckoning_b_is_past_the_thesis_operating_point(study):
    """Table 6.4, Fig. 6.6.5: B at eps = 0.05 broadcasts in at most 30 % of the steps (thesis
    0.22) at most 5 % above its time-triggered RMSE over the run (the thesis' measure), and in
    flight within 1 cm of it (there the time-triggered error is millimetres, so a percentage
    says nothing; a centimetre moves no footprint that matters); the thesis' held padding
    broadcasts more."""
    summary, _, _ = study
    by_eps = summary["points"]["B"]["5"]
    assert mean(by_eps["0.05"], "rho") <= 0.30
    assert mean(by_eps["0.05"], "rmse_m") <= 1.05 * mean(by_eps["0.00"], "rmse_m")
    assert (
        mean(by_eps["0.05"], "rmse_in_flight_m") <= mean(by_eps["0.00"], "rmse_in_flight_m") + 0.01
    )
    assert mean(summary["hold"]["B"]["0.05"], "rho") > mean(by_eps["0.05"], "rho")


def test_rho_is_roughly_constant_across_n(study):
    """Fig. 6.6.9: at eps = 0.05 rho hardly depends on the swarm size."""
    summary, _, _ = study
    rho = [mean(summary["points"]["A"][n]["0.05"], "rho") for n in ("3", "5", "8")]
    assert max(rho) - min(rho) < 0.05


def test_no_run_at_eps_up_to_0_2_comes_closer_than_d_safe(study):
    """Fig. 6.6.7, and under 20 % loss with a one-step delay: zero tolerance."""
    summary, metrics, _ = study
    assert summary["d_min_all_runs_eps_le_0.2_m"] >= summary["d_safe_m"]
    lossy = [m for label, m in metrics.items() if label.startswith("A_loss")]
    assert lossy and min(m["min_distance_m"] for m in lossy) >= summary["d_safe_m"]


def test_pruned_swarms_keep_d_safe_and_the_figures_are_written(study):
    """Neighbour pruning (comm.radius_m) plans around at most 8 neighbours: at every N of the
    scale points no pair comes inside d_safe, zero tolerance. (Its speed, N = 32 faster than
    real time, is `mascot bench`'s row, not a timed test.)"""
    summary, _, out = study
    assert {"8", "16"} <= set(summary["scale"])
    for n, p in summary["scale"].items():
        assert p["d_min_m"] >= 2.0, n
    assert (out / "rho_vs_eps.png").is_file()
    assert (out / "heatmap" / "trigger_heatmap.png").is_file()
