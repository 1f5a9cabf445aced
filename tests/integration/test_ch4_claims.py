"""The thesis' ch. 4 claims, on the full study of `mascot reproduce ch4` (slow: ~8 min)."""

import numpy as np
import pytest

from mascot.systems.path_nmpc.study import PATHS

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def study(run_study, tmp_path_factory):
    return run_study("ch4", tmp_path_factory.mktemp("reproduce_ch4"), quick=False)


def test_table_4_2_area_grows_with_n_by_roughly_30_percent(study):
    """Each N's area over N = 3's on the same bandwidth field: more agents cover more."""
    summary, _ = study
    for path in PATHS:
        n5, n6 = (summary["table_4_2_normalised_area"][path][k]["mean"] for k in ("n5", "n6"))
        assert 1.0 < n5 < n6, path
        assert 1.15 <= n6 <= 1.50, (path, n6)  # thesis: +28 % to +37 %


def test_table_4_3_efficiency_of_order_0_8_to_0_95(study):
    summary, _ = study
    etas = np.array(
        [[summary["table_4_3_efficiency_eta"][p][f"n{n}"]["mean"] for n in (3, 5, 6)]
         for p in PATHS]
    )  # fmt: skip
    assert np.all((etas >= 0.75) & (etas <= 1.0))
    # More agents, harder to move together: eta(N=6) < eta(N=3) on every path.
    assert np.all(etas[:, 2] < etas[:, 0])


def test_efficiency_decreases_with_leader_speed(study):
    """Sec. 4.6 (0.90 > 0.86 > 0.82): over 10 paired seeds, eta at 0.70 m/s is higher than at
    0.95 m/s with the 95 % interval of the difference above zero."""
    summary, _ = study
    eta = [summary["speed_study_efficiency_eta"][v]["mean"] for v in ("0.70", "0.80", "0.95")]
    assert eta[0] > eta[1] > eta[2]
    low, _ = summary["speed_study_paired_difference"]["0.70-0.95"]["ci95"]
    assert low > 0


def test_every_agent_tracks_its_altitude_after_the_transient(study):
    """Fig. 4.6.6. The reference moves with the bandwidth under the agent; where the field is
    steep it changes faster than |u_z| <= 0.1 m/s allows, so "almost perfect" is read as an
    RMSE below 0.5 m for the median agent and below 1 m (1/6 of the 6 m range) for every agent."""
    _, metrics = study
    rmse = np.concatenate(
        [m["altitude_rmse_after_transient_m"]["per_agent"] for m in metrics.values()]
    )
    with_transient = [m["altitude_rmse_m"]["overall"] for m in metrics.values()]
    after = [m["altitude_rmse_after_transient_m"]["overall"] for m in metrics.values()]
    assert np.median(rmse) <= 0.5
    assert rmse.max() <= 1.0
    # The start-up climb from 6 m dominates the error: it shrinks once it is over.
    assert np.median(after) < np.median(with_transient)


def test_safety_distance_holds_in_every_run_with_the_filter(study):
    """(4.5) with zero tolerance in all runs with the filter; no failure; every mission ends."""
    _, metrics = study
    for label, m in metrics.items():
        assert m["solver_failures"] == 0, label
        assert m["mission_complete"], label
        if "nofilter" not in label:
            assert m["min_distance_m"] >= m["safety_distance_m"], label
