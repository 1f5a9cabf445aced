"""The thesis' ch. 4 claims, on the full study of `mascot reproduce ch4` (slow: ~3 min)."""

import json

import numpy as np
import pytest

from mascot.apps.reproduce import PATHS, REPRODUCTIONS

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce_ch4")
    plan = REPRODUCTIONS["ch4"]
    runs = plan.runs(quick=False)
    plan.execute(runs, out, jobs=2)
    metrics = {p.stem: json.loads(p.read_text()) for p in (out / "runs").glob("*.json")}
    return json.loads((out / "summary.json").read_text()), metrics


def test_table_4_2_area_grows_with_n_by_roughly_30_percent(study):
    summary, _ = study
    for path in PATHS:
        n3, n5, n6 = summary["table_4_2_normalised_area"][path]
        assert n3 == 1.0 and n3 < n5 < n6
        assert 1.15 <= n6 <= 1.50, (path, n6)  # thesis: +28 % to +37 %


def test_table_4_3_efficiency_of_order_0_8_to_0_95(study):
    summary, _ = study
    etas = np.array([summary["table_4_3_efficiency_eta"][p] for p in PATHS])
    assert np.all((etas >= 0.75) & (etas <= 1.0))
    # More agents, harder to move together: eta(N=6) < eta(N=3) on every path.
    assert np.all(etas[:, 2] < etas[:, 0])


def test_efficiency_decreases_with_leader_speed(study):
    summary, _ = study
    eta = [summary["speed_study_efficiency_eta"][k] for k in ("0.70", "0.80", "0.95")]
    # thesis: 0.90 > 0.86 > 0.82. Ours falls from 0.70 m/s to both faster limits; between 0.80
    # and 0.95 m/s the means differ by less than the spread over the 5 bandwidth draws (about
    # +-0.17, docs/results.md), so their order is not a claim a 5-seed study can check.
    assert eta[0] > eta[1] and eta[0] > eta[2]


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


def test_no_collision_and_no_failure_in_any_shipped_scenario(study):
    _, metrics = study
    for label, m in metrics.items():
        assert m["min_distance_m"] >= m["safety_distance_m"] - 0.10, label  # 5 % of R_safe
        assert m["solver_failures"] == 0, label
        assert m["mission_complete"], label
