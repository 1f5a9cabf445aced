"""Issue 21's fault claims on experiment A (`mascot reproduce faults`): with 20 % of the plan
copies lost and every copy a step late, no pair closes below d_safe, the leader still flies its
path, and the formation error is reported against the perfect network's."""

import pytest

from mascot.run.registry import runner_for
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR


def run(*sets: str) -> dict:
    sc = load_scenario(EXPERIMENTS_DIR / "ch6_expA_n5.toml", ["comm.epsilon=0.05", *sets])
    runner = runner_for(sc)
    return runner.metrics(sc, runner.build(sc).run())


@pytest.mark.parametrize("seed", [0, 3])
def test_twenty_percent_loss_and_a_late_step_keep_d_safe_and_the_path(seed):
    """The issue's 50 ms delay is flown as one 100 ms control step (the harsher case): the
    closest approach stays >= d_safe (zero tolerance), the leader tracks its reference within
    0.2 m RMS (the same order as on the perfect network), and the formation error is finite
    and within twice the perfect network's."""
    faulty = run("comm.loss=0.2", "comm.delay_steps=1", f"seed={seed}")
    perfect = run(f"seed={seed}")
    assert faulty["messages_lost"]["total"] > 0
    assert faulty["min_distance_m"] >= faulty["safety_distance_m"]
    assert faulty["leader_tracking_rmse_m"] <= 0.2
    assert (
        perfect["formation_rmse_m"] <= faulty["formation_rmse_m"] <= 2 * perfect["formation_rmse_m"]
    )


@pytest.mark.slow
def test_the_fault_study_runs_and_plots(run_study, tmp_path):
    summary, runs = run_study("faults", tmp_path, quick=True)
    assert list(summary["points"]) == ["0.0", "0.1", "0.2", "0.3", "0.5"]
    assert (tmp_path / "faults.png").is_file()
    assert min(min(p["d_min_m"]) for p in summary["points"].values()) >= summary["d_safe_m"]
