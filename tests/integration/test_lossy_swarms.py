"""Every swarm flies on a lossy, delayed channel (`comm.loss`, `comm.delay_steps`,
`comm.jitter_steps`, the same keys and transport in every swarm): the agents decide with
whatever has arrived, a lost message is never an exception, and what the loss cost is in the
metrics."""

from __future__ import annotations

import numpy as np
import pytest

from mascot.run.pipeline import simulate
from mascot.run.registry import runner_for
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR

LOSSY = ("comm.loss=0.2", "comm.delay_steps=1", "comm.jitter_steps=1")
# Short missions of ch. 4, 5 and 7, long enough for hundreds of lost copies.
CASES = {
    "ch4": ("ch4_sine_n5.toml", ["simulation.max_time_s=40"]),
    "ch5": ("ch5_rect_n3.toml", ["simulation.max_time_s=60"]),
    "ch7": ("ch7_grid_n9.toml", ["simulation.max_time_s=20"]),
    "ch7-rendezvous": ("ch7_grid_n9.toml", [
        "simulation.max_time_s=5", 'grid.start="random"', "grid.start_box_m=24"]),
}  # fmt: skip


def _run(name: str, *extra: str):
    file, overrides = CASES[name]
    sc = load_scenario(EXPERIMENTS_DIR / file, [*overrides, *extra])
    runner_for(sc).check(sc)
    return simulate(sc)


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_swarm_at_20_percent_loss_completes_its_run(name):
    out = _run(name, *LOSSY)
    m = out.metrics
    assert m["messages_lost"]["total"] > 100  # the channel did lose copies
    sent = np.asarray(m["messages_sent"]["per_agent"])
    assert (sent > 0).all()  # and every agent went on talking
    assert np.isfinite(out.result.positions).all()
    assert m["mission_time_s"] > 0


def test_the_same_seed_loses_the_same_copies():
    a, b = _run("ch7", *LOSSY), _run("ch7", *LOSSY)
    assert a.metrics["messages_lost"] == b.metrics["messages_lost"]
    np.testing.assert_array_equal(a.result.positions, b.result.positions)
    c = _run("ch7", *LOSSY, "seed=1")
    assert c.metrics["messages_lost"] != a.metrics["messages_lost"]


def test_the_leader_follower_metrics_say_when_the_safety_filter_decided_on_estimates():
    """The safety filter's guarantee (4.5) assumes exact states from everyone: on the ideal
    channel it always has them, on a lossy one the metrics count the decisions it took on an
    estimated state, and the run is flagged."""
    ideal = _run("ch4").metrics
    assert ideal["stale_state_decisions"] == 0 and ideal["safety_filter_exact_states"]
    assert ideal["messages_lost"]["total"] == 0
    lossy = _run("ch4", *LOSSY).metrics
    assert lossy["stale_state_decisions"] > 0 and not lossy["safety_filter_exact_states"]


def test_on_the_grid_the_velocity_bound_holds_whatever_the_channel():
    """(7.27) bounds every axis' speed by M from any reference, so a reference computed from a
    stale neighbour cannot break it (the theorem of Sec. 7.3; zero tolerance)."""
    out = _run("ch7", "comm.loss=0.3", "comm.delay_steps=2", "comm.jitter_steps=2")
    bound = out.metrics["velocity_bound_mps"]
    assert max(out.metrics["max_speed_mps"].values()) < bound
    assert np.abs(out.result.velocities).max() < bound
