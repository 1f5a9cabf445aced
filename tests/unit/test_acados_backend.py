"""The optional acados backend (controllers.acados_backend) solves the same `StageOcp` as the
condensed `OcpSolver`: the ch. 6 follower's closed loop is the same trajectory, a cached solver
is not recompiled, a failed solve falls back like OcpSolver. Skipped without the extra
`mascot[acados]` (comma-deps-acados), except the test of the error that says so."""

import importlib.util
import time

import numpy as np
import pytest

from mascot.controllers.acados_backend import AcadosOcpBackend
from mascot.controllers.formation_dmpc import FAR_M, DmpcSettings, StageParams, dmpc_ocp
from mascot.controllers.ocp import OcpSolver
from mascot.models.dynamics import VelocityLag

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
    return StageParams(k).pack(ref, 3.0, 0.8, D_MIN, others)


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
    pytest.importorskip("acados.acados_template", reason="needs the extra mascot[acados]")
    return tmp_path_factory.mktemp("acados-cache")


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


@pytest.mark.skipif(
    importlib.util.find_spec("acados") is not None, reason="the extra is installed here"
)
def test_without_the_extra_the_error_says_how_to_install_it():
    with pytest.raises(ImportError, match=r"mascot\[acados\]"):
        AcadosOcpBackend(dmpc_ocp(settings()))
