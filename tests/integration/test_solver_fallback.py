"""The one fallback policy of every MPC (`controllers.mpc`): failed solves never crash a
mission, they are counted, and the run warns once."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from mascot.controllers.nmpc import SolveResult
from mascot.errors import SolverFallbackWarning
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.swarm.leader_follower.metrics import leader_follower_metrics
from mascot.systems.et_dmpc.build import build_mission
from mascot.systems.et_dmpc.metrics import et_dmpc_metrics
from mascot.systems.path_nmpc.build import build_swarm_mission


class _Failing:
    """An RTI's QP that never succeeds (the solver hands back its warm start)."""

    def solve(self, w0, p):
        return SolveResult(w=np.asarray(w0, dtype=float), success=False, status="forced")


def _fail_from(mission, k0: int):
    """Every agent's solver fails from its k0-th solve on."""
    for agent in mission.agents:
        mpc = agent.controller.mpc if hasattr(agent, "controller") else agent.solver
        inner = mpc.backend
        real, calls = inner._solver, [0]

        def solve(w0, p, real=real, calls=calls):
            calls[0] += 1
            return (real if calls[0] <= k0 else _Failing()).solve(w0, p)

        inner._solver = type("Switch", (), {"solve": staticmethod(solve)})()


def test_a_ch4_swarm_whose_solves_all_fail_brakes_keeps_its_distance_and_warns_once():
    sc = load_scenario(EXPERIMENTS_DIR / "ch4_sine_n5.toml", ["simulation.max_time_s=20"])
    mission = build_swarm_mission(sc)
    _fail_from(mission, 50)  # 5 s of normal flight, then nothing but failures
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = mission.run()
    fallbacks = [w for w in caught if issubclass(w.category, SolverFallbackWarning)]
    assert len(fallbacks) == 1 and "solver_failures" in str(fallbacks[0].message)
    m = leader_follower_metrics(result, transient_s=0.0, risk_overlap=0.35)
    steps, n = result.solver_failed.shape
    assert m["solver_failures"] == (steps - 50) * n
    # The shifted plan (N_c = 2 inputs), then braking at the rate bound (4.7) to hover (to the
    # round-off of the difference of two saturated commands, as in test_swarm).
    assert np.abs(np.diff(result.inputs, axis=0)).max() <= sc.nmpc.du_max_mps + 1e-15
    np.testing.assert_array_equal(result.inputs[-1], 0.0)
    assert m["min_distance_m"] >= 2 * sc.nmpc.r_safe_m  # the safety filter still decides


def test_a_ch6_swarm_whose_solves_fail_holds_its_position():
    sc = load_scenario(
        EXPERIMENTS_DIR / "ch6_expB_n5.toml",
        ['path.kind="figure_eight"', "path.laps=0.1", "swarm.n_agents=3"],
    )
    mission = build_mission(sc)
    _fail_from(mission, 5)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = mission.run()
    assert sum(issubclass(w.category, SolverFallbackWarning) for w in caught) == 1
    m = et_dmpc_metrics(result)
    assert m["solver_failures"] > 0
    # After the horizon's plan is used up (H = 20 failures) the command is zero velocity.
    np.testing.assert_array_equal(result.inputs[-5:], 0.0)


@pytest.mark.parametrize("k0", [0])
def test_a_failure_from_the_first_solve_is_survived(k0):
    sc = load_scenario(EXPERIMENTS_DIR / "ch4_sine_n5.toml", ["simulation.max_time_s=3"])
    mission = build_swarm_mission(sc)
    _fail_from(mission, k0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SolverFallbackWarning)
        result = mission.run()
    np.testing.assert_array_equal(result.inputs, 0.0)  # at rest, nothing planned: it holds
