"""The optional acados backend (controllers.acados_backend) solves the same `StageOcp` as the
condensed `OcpSolver`: the ch. 6 follower's closed loop is the same trajectory, a cached solver
is not recompiled, a failed solve falls back like OcpSolver; the ch. 4 leader's and follower's
problems (stage-varying W, hard g, linear cost c, move blocking) give the same RTI step and the
ch. 4 swarm the same flight. Skipped without the extra `mascot[acados]` (comma-deps-acados),
except the test of the error that says so.

The ch. 4 references are `OcpSolver(ocp, "rti")` with its QPs solved accurately: DAQP (an active
set, exact to rounding) for one step, piqp with its stopping tolerances at 1e-11 in closed loop.
At piqp's own 1e-8 (what the rti backend ships with) the leader's QPs, nearly degenerate (an LP
in the epigraph variable, input weights of 1e-3), are solved only to 2e-3 m/s (measured against
DAQP and acados), and the swarm flies 9e-3 m away from both within 10 s."""

import dataclasses
import importlib.util
import time

import casadi as ca
import numpy as np
import pytest

import mascot.controllers.qp as qp_solvers
from mascot.controllers.acados_backend import AcadosOcpBackend, _problem_key
from mascot.controllers.formation_dmpc import FAR_M, DmpcSettings, StageParams, dmpc_ocp
from mascot.controllers.ocp import OcpSolver
from mascot.models.dynamics import VelocityLag
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.systems.path_nmpc.build import build_swarm_mission

TABLE_6_2 = dict(
    horizon=20, model=VelocityLag(ts=0.1, tau=0.3), v_max=1.0, z_min=0.5, z_max=5.0, q_p=5.0,
    q_v=2.0, r=1.0, s=5.0, gamma_e=5.0, w_xy=10.0, w_z=2.0, w_cov=5.0, w_bw=1000.0, alpha_b=0.05,
    z_cov=5.0,
    collision_l1=100.0, collision_l2=100.0,
)  # fmt: skip
H = 20
D_MIN = 2.0
NEIGHBOUR = np.array([3.0, 1.2, 2.0])  # hovering 1.2 m beside the reference's path
# Measured: 6e-8 m (standard cost) and 4e-10 m (bandwidth-aware) over the 100 steps, the QP
# tolerance of HPIPM against DAQP's exact active set. 10 um is far below anything physical
# (motion capture resolves ~1 mm), and far above that noise.
AGREEMENT_M = 1e-5


def settings(k: int = 2, bandwidth_aware: bool = False, **changes) -> DmpcSettings:
    return DmpcSettings(neighbours=k, bandwidth_aware=bandwidth_aware, **{**TABLE_6_2, **changes})


def stage_params(step: int, k: int = 2) -> np.ndarray:
    """A reference moving at 0.7 m/s along y = 0 at 2 m, one neighbour close to its path and the
    others absent (`FAR_M` away)."""
    t = 0.1 * (step + np.arange(H + 1))
    ref = np.column_stack([0.7 * t + 2.5, np.zeros(H + 1), np.full(H + 1, 2.0)])
    others = np.stack([np.tile(NEIGHBOUR, (H + 1, 1))] + [np.full((H + 1, 3), FAR_M)] * (k - 1))
    return StageParams(k).pack(ref, 0 * ref, 3.0, 0.8, D_MIN, others)


def closed_loop(solver, steps: int = 100):
    """The follower from rest at 2 m, the plant the velocity-lag model, the state augmented with
    the previous input as in formation_dmpc. Positions (steps+1, 3), all successes, max slack."""
    lag = VelocityLag(ts=0.1, tau=0.3)
    x = np.zeros(9)
    x[2] = 2.0
    solver.reset()
    positions, ok, slack = [x[:3]], True, 0.0
    for step in range(steps):
        sol = solver.solve(x, stage_params(step))
        ok &= sol.success
        slack = max(slack, float(sol.slacks.max()))
        u = sol.inputs[0]
        x = np.concatenate([lag.step(x[:6], u), u])
        positions.append(x[:3])
    return np.array(positions), ok, slack


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    """The solvers' cache, where the default one is under XDG_CACHE_HOME = its grandparent (a
    mission builds its backends with the default)."""
    pytest.importorskip("acados.acados_template", reason="needs the extra mascot[acados]")
    return tmp_path_factory.mktemp("xdg") / "mascot" / "acados"


@pytest.mark.parametrize("bandwidth_aware", [False, True])
def test_closed_loop_agrees_with_the_condensed_rti(cache_dir, bandwidth_aware):
    """100 steps of 0.1 s: acados' multiple-shooting RTI and the condensed RTI (DAQP) fly the
    same trajectory, the neighbour's soft constraint holding without slack."""
    ocp = dmpc_ocp(settings(bandwidth_aware=bandwidth_aware))
    ours, ours_ok, _ = closed_loop(OcpSolver(ocp, "rti"))
    theirs, theirs_ok, slack = closed_loop(AcadosOcpBackend(ocp, cache_dir=cache_dir))
    assert ours_ok and theirs_ok
    assert np.abs(theirs - ours).max() < AGREEMENT_M
    assert slack < 1e-6
    closest = np.linalg.norm(theirs - NEIGHBOUR, axis=1).min()
    assert closest > D_MIN - 1e-6
    if not bandwidth_aware:  # it flies at the neighbour's altitude: the constraint binds
        assert closest < D_MIN + 1e-3
    assert np.abs(theirs[-1, 0] - (0.7 * 9.9 + 2.5)) < 0.1  # and it caught up with the reference


def test_a_second_construction_loads_the_cached_solver(cache_dir):
    """The same problem built again (a new but equal StageOcp) is loaded, not compiled (~8 s),
    and solves the same; a different problem gets its own solver."""
    first = AcadosOcpBackend(dmpc_ocp(settings()), cache_dir=cache_dir)
    fresh = getattr(dmpc_ocp, "__wrapped__", dmpc_ocp)(settings())  # past its lru_cache
    assert fresh is not first.ocp
    start = time.perf_counter()
    second = AcadosOcpBackend(fresh, cache_dir=cache_dir)
    elapsed = time.perf_counter() - start
    assert not second.compiled and second.directory == first.directory
    assert elapsed < 2.0
    x0 = np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    for step in range(3):
        a, b = first.solve(x0, stage_params(step)), second.solve(x0, stage_params(step))
        np.testing.assert_array_equal(a.inputs, b.inputs)
        np.testing.assert_array_equal(a.states, b.states)
    other = AcadosOcpBackend(dmpc_ocp(settings(r=2.0)), cache_dir=cache_dir, wrapper="ctypes")
    assert other.directory != first.directory


def test_a_failed_solve_returns_the_shifted_previous_solution(cache_dir):
    """As OcpSolver: success=False and the last solution shifted one stage (last input held)."""
    backend = AcadosOcpBackend(dmpc_ocp(settings()), cache_dir=cache_dir)
    x0 = np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    good = backend.solve(x0, stage_params(0))
    assert good.success and good.states.shape == (H + 1, 9) and good.inputs.shape == (H, 3)
    broken = stage_params(0)
    broken[5, 0] = np.nan
    bad = backend.solve(x0, broken)
    assert not bad.success and bad.status != "ACADOS_SUCCESS"
    np.testing.assert_array_equal(bad.inputs[:-1], good.inputs[1:])
    np.testing.assert_array_equal(bad.inputs[-1], good.inputs[-1])
    np.testing.assert_array_equal(bad.states[0], x0)
    assert backend.solve(x0, stage_params(0)).success  # and it recovers


# ch. 4: the shipped scenario's leader and first follower, as its wiring builds them.
CH4 = EXPERIMENTS_DIR / "ch4_sine_n5.toml"
CH4_STEP_AGREEMENT = 1e-6  # m/s, one RTI step against the exact QP solution (measured 1e-8)
# Measured 1e-6 m over the 100 steps. Beyond ~11 s two followers meet at the collision distance
# and the closed loop becomes sensitive: two rti runs differing only in their QP solver (DAQP,
# piqp at 1e-11) are 0.7 m apart by 30 s, and acados no closer to either.
CH4_FLIGHT_AGREEMENT_M = 1e-4


@pytest.fixture(scope="module")
def ch4_agents(cache_dir):
    return build_swarm_mission(load_scenario(CH4)).agents


@pytest.fixture
def accurate_piqp(monkeypatch):
    """piqp (the rti backend's QP solver) stopping at 1e-11 instead of 1e-8 (module docstring)."""
    setup = qp_solvers.PiqpQp.__init__

    def tight(self):
        setup(self)
        st = self._qp.settings
        st.eps_abs = st.eps_rel = st.eps_duality_gap_abs = st.eps_duality_gap_rel = 1e-11

    monkeypatch.setattr(qp_solvers.PiqpQp, "__init__", tight)


def leader_cases(agent, rng):
    """(swarm state, x0, stage params): tracking and recovery, a reference 0.3-3 m away in a
    random direction moving at 0.7 m/s, the leader starting at a random input."""
    ctrl = agent.controller
    for k in range(6):
        state = "tracking" if k % 2 == 0 else "recovery"
        s0 = np.array([50.0, 50.0, 6.0]) + rng.normal(0.0, 0.3, 3)
        x0 = np.concatenate([s0, rng.uniform(-0.1, 0.1, 3) * [5, 5, 1]])
        heading = rng.normal(size=2)
        ahead = rng.uniform(0.3, 3.0) + 0.07 * np.arange(1, ctrl.n_p + 1)
        ref = s0[:2] + ahead[:, None] * heading / np.linalg.norm(heading)
        params = ctrl.parameters(rng.uniform(4.5, 9.5), agent.weights[state], path_ref=ref)
        yield state, x0, params


def follower_cases(agent, rng):
    """Tracking and recovery with the others 7-12 m away, then the collision row binding: the
    leader 8 m ahead on +x and another agent just beyond where the follower would get to."""
    ctrl = agent.controller
    mask = np.array([1.0, 1.0, 1.0, 0.0])
    for k in range(4):
        state = "tracking" if k % 2 == 0 else "recovery"
        s0 = np.array([50.0, 50.0, 6.0]) + rng.normal(0.0, 0.3, 3)
        x0 = np.concatenate([s0, rng.uniform(-0.1, 0.1, 3) * [5, 5, 1]])
        angle = rng.uniform(0.0, 2 * np.pi, 4)
        xy = s0[:2] + rng.uniform(7.0, 12.0, (4, 1)) * np.column_stack(
            [np.cos(angle), np.sin(angle)]
        )
        others = np.column_stack([xy, s0[2] + rng.normal(0.0, 0.3, 4)])
        stages = np.repeat(others[:, None], ctrl.n_p, axis=1)
        params = ctrl.parameters(6.0, agent.weights[state], others=stages, neighbour_mask=mask)
        yield state, x0, params
    # Unconstrained it would reach x = 50.24 m; the other agent sits 4.35 m beyond.
    x0 = np.array([50.0, 50.0, 6.0, 0.3, 0.0, 0.0])
    others = np.array([[58.0, 50.0, 6.0], [54.59, 50.0, 6.0], [40, 60, 6], [40, 40, 6]])
    stages = np.repeat(others[:, None], ctrl.n_p, axis=1)
    params = ctrl.parameters(6.0, agent.weights["tracking"], others=stages, neighbour_mask=mask)
    yield "collision", x0, params


@pytest.mark.parametrize("role", ["leader", "follower"])
def test_ch4_rti_step_agrees_with_the_condensed_rti(cache_dir, ch4_agents, role):
    """Two RTI steps from rest: acados (EXTERNAL cost for the leader's c, blocking by the state
    copy of the held inputs) and the condensed RTI give the same inputs, the rate bound (4.7)
    active, the follower's collision row binding without slack."""
    agent = ch4_agents[0 if role == "leader" else 1]
    ocp, du_max = agent.controller.ocp, agent.controller.limits.du_max
    h = ca.Function("h", [ocp.x, ocp.p], [ocp.h])
    cases = (leader_cases if role == "leader" else follower_cases)(agent, np.random.default_rng(4))
    theirs, ours = AcadosOcpBackend(ocp, cache_dir=cache_dir), OcpSolver(ocp, "rti", qp="daqp")
    rate_active = binding = False
    for state, x0, params in cases:
        theirs.reset()
        ours.reset()
        for _ in range(2):
            a, b = theirs.solve(x0, params), ours.solve(x0, params)
            assert a.success and b.success
            # In recovery the leader's epigraph variable t has no cost: any t >= |e| is optimal.
            n = 3 if state == "recovery" and role == "leader" else ocp.n_u
            assert np.abs(a.inputs[:, :n] - b.inputs[:, :n]).max() < CH4_STEP_AGREEMENT
            np.testing.assert_allclose(a.slacks, b.slacks, atol=1e-9)
        rate = np.abs(np.diff(np.vstack([x0[3:], b.inputs[:, :3]]), axis=0)).max()
        assert rate < du_max + 1e-9
        rate_active |= rate > du_max - 1e-9
        if state == "collision":
            rows = np.array([h(x, params[k]).full().ravel() for k, x in enumerate(b.states)])
            assert rows[1:].min() > -1e-9 and rows[1:, 1].min() < 1e-9  # the second one binds
            assert a.slacks.max() < 1e-9
            binding = True
    assert rate_active and binding == (role == "follower")


def test_ch4_closed_loop_agrees_with_the_condensed_rti(cache_dir, monkeypatch, accurate_piqp):
    """The shipped ch. 4 scenario for 10 s with nmpc.backend = acados flies the swarm where
    nmpc.backend = rti does (module docstring: with piqp at 1e-11)."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache_dir.parent.parent))
    flights = {}
    for backend in ("rti", "acados"):
        sc = load_scenario(CH4, [f"nmpc.backend={backend}", "simulation.max_time_s=10"])
        flights[backend] = build_swarm_mission(sc).run()
        assert not np.any(flights[backend].solver_failed)
    assert flights["rti"].positions.shape == (101, 5, 3)
    gap = np.abs(flights["acados"].positions - flights["rti"].positions).max()
    assert gap < CH4_FLIGHT_AGREEMENT_M


def test_the_cache_key_covers_the_stage_form(cache_dir, ch4_agents):
    """Two problems that differ in any field of the stage form never share a solver."""
    ocp = ch4_agents[0].controller.ocp
    w = ocp.stage_weights.copy()
    w[-1, 0] = 0.5
    changed = [
        dict(w=w),
        dict(ubg=np.where(np.isfinite(ocp.ubg), 2 * ocp.ubg, ocp.ubg)),
        dict(g=2 * ocp.g),
        dict(c=2 * ocp.c),
        dict(c=None),
        dict(control_horizon=3),
        dict(control_horizon=None),
        dict(held=(0, 1)),
    ]
    options = {"h_cap": 1.0}
    keys = [_problem_key(dataclasses.replace(ocp, **c), options) for c in [{}, *changed]]
    assert len(set(keys)) == len(keys)


@pytest.mark.skipif(
    importlib.util.find_spec("acados") is not None, reason="the extra is installed here"
)
def test_without_the_extra_the_error_says_how_to_install_it():
    with pytest.raises(ImportError, match=r"mascot\[acados\]"):
        AcadosOcpBackend(dmpc_ocp(settings()))
