"""The agent runtime reproduces the centralised loops it replaced, and every agent of every
system passes the conformance check `mascot.testing.check_agent`."""

import sys
from pathlib import Path

import numpy as np
import pytest

from mascot.run.registry import runner_for
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.systems.et_dmpc.build import build_mission
from mascot.systems.grid.build import build_grid_mission
from mascot.systems.online_planner.build import build_coverage_mission
from mascot.systems.path_nmpc.build import build_swarm_mission
from mascot.testing import check_mission_agents

GOLDEN_DIR = Path(__file__).parents[1] / "golden"
sys.path.insert(0, str(GOLDEN_DIR))
from make_golden import GOLDEN  # noqa: E402

# Positions and references, m: round-off over a few thousand steps, far below any physical
# scale of the missions (footprints of metres, R_safe = 2 m).
ATOL_M = 1e-9


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_the_runtime_reproduces_the_golden_trace(name):
    file, overrides, build, keep = GOLDEN[name]
    result = build(load_scenario(EXPERIMENTS_DIR / file, overrides)).run()
    golden = np.load(GOLDEN_DIR / f"{name}.npz")
    for key in keep:
        got, want = np.asarray(getattr(result, key)), golden[key]
        assert got.shape == want.shape, (key, got.shape, want.shape)
        if got.dtype == bool or key == "mission_start":
            np.testing.assert_array_equal(got, want, err_msg=key)
        else:
            np.testing.assert_allclose(got, want, rtol=0, atol=ATOL_M, err_msg=key)


# Short missions of every swarm, each exercising what its agents exchange (ch. 4 in recovery
# then tracking; ch. 7 a rendezvous then the mission).
CONFORMANCE = {
    "ch4": ("ch4_sine_n5.toml", [
        "simulation.max_time_s=3", "swarm.n_agents=3", "swarm.initial_spacing_m=12"]),
    "ch5": ("ch5_rect_n3.toml", ["simulation.max_time_s=3"]),
    "ch5-baseline": ("ch5_rect_n3.toml", ["simulation.max_time_s=3", "planner.kind=boustrophedon"]),
    "ch6": ("ch6_expA_n5.toml", [
        'path.kind="figure_eight"', "path.laps=0.1", "swarm.n_agents=3", "comm.epsilon=0.05"]),
    "ch7": ("ch7_grid_n9.toml", [  # a 20 s rendezvous, then 1 s of mission
        "simulation.max_time_s=1", 'grid.start="random"', "grid.start_box_m=24"]),
}  # fmt: skip


@pytest.mark.parametrize("system", sorted(CONFORMANCE))
def test_every_agent_passes_the_conformance_check(system):
    """Every agent of every swarm replays bit for bit from its measurements and inbox, keeps
    to its schedule, and decides within its bounds on an empty, partial, duplicated,
    reordered or late inbox (`mascot.testing.check_agent`)."""
    file, overrides = CONFORMANCE[system]
    sc = load_scenario(EXPERIMENTS_DIR / file, overrides)
    runner = runner_for(sc)
    runner.check(sc)
    build = {"4": build_swarm_mission, "5": build_coverage_mission, "6": build_mission,
             "7": build_grid_mission}[system[2]]  # fmt: skip
    check_mission_agents(lambda: build(sc))


def test_traffic_is_counted_message_by_message():
    """Every step a ch. 4 agent sends its state (8 B header + 2 x 3 f8 = 56 B) and its plan
    (8 + 2 B length + (Np + 1) x 3 f8 = 154 B for Np = 5); a follower adds its risk report
    (8 + 8 = 16 B), the leader the swarm state (8 + 1 = 9 B)."""
    from mascot.metrics.communication import communication_metrics

    sc = load_scenario(
        EXPERIMENTS_DIR / "ch4_sine_n5.toml", ["simulation.max_time_s=2", "swarm.n_agents=3"]
    )
    result = build_swarm_mission(sc).run()
    steps = len(result.time) - 1
    assert result.messages_sent.tolist() == [3 * steps] * 3
    assert result.bytes_sent.tolist() == [steps * (56 + 154 + 9)] + [steps * (56 + 154 + 16)] * 2
    assert (result.exchange_rounds == 4).all()
    m = communication_metrics(result)
    assert m["traffic_kbps"]["per_agent"][1] == pytest.approx(226 * 8 / 1e3 * 10)  # 10 Hz
    # ch. 7: a state message per agent and step; the leader's reference (8 + 2 f8 = 24 B)
    # once the mission runs.
    sc7 = load_scenario(EXPERIMENTS_DIR / "ch7_grid_n9.toml", ["simulation.max_time_s=0.5"])
    grid = build_grid_mission(sc7).run()
    steps = len(grid.time) - 1
    assert grid.bytes_sent.tolist() == [steps * (56 + 24)] + [steps * 56] * 8
