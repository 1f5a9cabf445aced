"""The ch. 5 study of `mascot reproduce ch5 --quick` (slow: ~4 min on 2 cores): the thesis'
claims on coverage, swarm size, bandwidth profiles and altitude, the baseline beside the
online planner, and the safety distance in every run."""

import numpy as np
import pytest

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def study(run_study, tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce_ch5")
    return run_study("ch5", out, quick=True)


def test_full_coverage_with_rare_small_holes(study):
    """Sec. 5.4, 5.6.1: "full coverage with rare and small unexplored spots", read as >= 97 %
    of the area on the rectangle, the triangle and the pentagon (the issue's bound)."""
    summary, _ = study
    for r in (*summary["sizes"].values(), *summary["shapes"].values()):
        assert min(r["coverage_pct"]) >= 97.0
        assert all(done for done in r["mission_complete"])


def test_more_agents_finish_sooner(study):
    """Fig. 5.4.4: the mission gets shorter as N grows."""
    summary, _ = study
    times = [np.mean(r["mission_time_s"]) for r in summary["sizes"].values()]
    assert all(b < a for a, b in zip(times, times[1:], strict=False))


def test_the_swath_is_wider_where_the_bandwidth_is_high(study):
    """Sec. 5.6.3: under the diagonal and horizontal steps the union shape is larger (the turns
    wider) in the high-bandwidth region: by more than a metre, the scale of the 0.1 m/s
    altitude rate over a lane."""
    summary, _ = study
    for name in ("diagonal", "horizontal"):
        w = summary["profiles"][name]["swath_width_m"]
        assert w["high_bandwidth"] > w["low_bandwidth"] + 1.0


def test_the_bandwidth_profile_missions_cover_the_square(study):
    """Sec. 5.6.3, Figs. 5.6.4-5.6.5: under the diagonal and the horizontal step the swarm
    covers the square too (>= 97 %, within the mission's time limit). With one undamped RTI
    per sample (`nmpc.levenberg_marquardt = 0`) the horizontal mission stalled in a recovery
    for 600 s and ran out of time at 84 % (docs/thesis-notes.md)."""
    summary, _ = study
    for name in ("diagonal", "horizontal"):
        r = summary["profiles"][name]
        assert r["mission_complete"] and r["coverage_pct"] >= 97.0


def test_the_altitude_moves_toward_its_reference(study):
    """Fig. 5.6.3: the altitude follows the reference's gradient within |u_z| <= 0.1 m/s: away
    from it by more than 0.5 m, an agent climbs or descends toward it most of the time."""
    summary, _ = study
    assert min(summary["shapes"]["pentagon"]["toward_reference"]) > 0.5


def test_every_input_keeps_its_bound(study):
    """Eq. (5.5), zero tolerance, in every run: leader 0.7 m/s, followers 1 m/s per axis, 0.1
    m/s vertically (Sec. 5.6)."""
    _, runs = study
    for m in runs.values():
        u = m["max_abs_input_mps"]
        assert u["leader_xy"] <= 0.7 and u["followers_xy"] <= 1.0 and u["z"] <= 0.1


def test_the_lane_altitude_baseline_covers_and_keeps_below_the_supported_altitude(study):
    """The baseline (the same swarm on fixed lanes, each at the lowest altitude the bandwidth
    supports along it) covers >= 99 % of every area, and its agents fly above that altitude
    less often than the online planner's, whose altitude references are local but whose NMPC
    trades them against the formation: the online planner's advantage is not video quality."""
    summary, _ = study
    for v in summary["versus"].values():
        lane = v["baseline_lane"]
        assert lane["coverage_pct"] >= 99.0
        assert lane["above_supported"] < v["online"]["above_supported"]


def test_no_two_agents_come_closer_than_the_safety_distance(study):
    """Eq. (5.4) with zero tolerance, in every run of the study."""
    _, runs = study
    assert all(m["min_distance_m"] >= m["safety_distance_m"] for m in runs.values())


def test_the_altitude_weight_barely_changes_the_mission(study):
    """Sec. 5.7.4: w_z "only slightly affects the performance metrics": the coverage within
    half a percentage point and the mission time within 1 %. The control effort and the path
    length are not asserted: at the thesis' optimum they vary by up to 19 % and 6 % over
    w_z = 0.5 ... 10, as much as over w_du and w_l (docs/results.md, ch. 5)."""
    summary, _ = study
    rows = summary["sensitivity"]["w_z"]["rows"]
    coverage = [r["coverage_pct"] for r in rows]
    times = [r["mission_time_s"] for r in rows]
    assert max(coverage) - min(coverage) <= 0.5
    assert max(times) <= 1.01 * min(times)
