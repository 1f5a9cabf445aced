"""The baselines `mascot bench` times mascot against solve the same problems: a ratio against
a baseline that did something else would mean nothing."""

from __future__ import annotations

import numpy as np

from mascot.benchmarks.condensed_ch4 import CondensedNmpc
from mascot.benchmarks.grid_loop import vectorised_grid_mission
from mascot.controllers.nmpc import ExactSolver
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.systems.grid.build import build_grid_mission
from mascot.systems.path_nmpc.build import build_swarm_mission


def test_the_vectorised_grid_loop_flies_the_agent_mission_bit_for_bit():
    sc = load_scenario(EXPERIMENTS_DIR / "ch7_grid_n9.toml", ["simulation.max_time_s=10"])
    agents = build_grid_mission(sc).run()
    np.testing.assert_array_equal(vectorised_grid_mission(sc), agents.positions)


def test_the_hand_condensed_ch4_problem_is_the_stage_form_problem():
    """Both statements of (4.2)-(4.18), solved to convergence from the same measured state and
    parameters (recorded in a mission), have the same optimal first input (1e-6 m/s: IPOPT's
    tolerance)."""
    sc = load_scenario(EXPERIMENTS_DIR / "ch4_sine_n5.toml", ["simulation.max_time_s=3"])
    mission = build_swarm_mission(sc)
    seen = {}
    for agent in mission.agents[:2]:  # the leader and a follower
        mpc, solve = agent.controller.mpc, agent.controller.mpc.solve

        def record(x0, params, solve=solve, i=agent.index):
            seen[i] = (x0.copy(), params.copy())
            return solve(x0, params)

        mpc.solve = record
    mission.run()
    for i, (x0, params) in seen.items():
        ctrl = mission.agents[i].controller
        stage = _converged_first_input(ctrl, x0, params)
        hand = CondensedNmpc(ctrl.ocp_settings)
        exact = ExactSolver(hand.problem).solve(
            np.zeros(hand.problem.n_w), hand.parameters(x0, params)
        )
        assert exact.success
        np.testing.assert_allclose(exact.w[:3], stage, atol=1e-6)


def _converged_first_input(ctrl, x0, params) -> np.ndarray:
    from mascot.controllers.ocp import OcpSolver

    sol = OcpSolver(ctrl.ocp, "exact").solve(x0, params)
    assert sol.success
    return sol.inputs[0, :3]
