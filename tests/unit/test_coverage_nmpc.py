"""The coverage NMPC (Eqs. (4.2)-(4.18)) and its solver backends."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mascot.controllers.coverage_nmpc import AgentLimits, CoverageNmpc, smooth_inf_norm
from mascot.controllers.nmpc import SolveResult
from mascot.controllers.ocp import condense
from mascot.models.dynamics import SingleIntegrator

N = 4
COMMON = dict(
    n_agents=N,
    model=SingleIntegrator(0.1),
    n_p=5,
    n_c=2,
    r_overlap=0.4,
    r_safe=2.0,
    tan_half_aperture=1.0,
    smooth_eps=0.05,
    collision_penalty=1000.0,
)
LEADER_LIMITS = AgentLimits(uxy_max=0.7, uz_max=0.1, du_max=0.1, z_min=4.0, z_max=10.0)
FOLLOWER_LIMITS = AgentLimits(uxy_max=1.0, uz_max=0.1, du_max=0.1, z_min=4.0, z_max=10.0)


def leader(backend="rti"):
    return CoverageNmpc(index=0, limits=LEADER_LIMITS, backend=backend, **COMMON)


def follower(backend="rti"):
    return CoverageNmpc(index=1, limits=FOLLOWER_LIMITS, backend=backend, **COMMON)


def follower_params(ctrl, others, weights=(0.5, 1.5, 0.001, 0.001, 0.0)):
    mask = np.r_[1.0, np.zeros(N - 2)]
    return ctrl.parameters(7.0, np.array(weights), others=others, neighbour_mask=mask)


def static_others(points):
    return np.repeat(np.asarray(points, float)[:, None, :], 5, axis=1)


def test_smooth_inf_norm_error_is_bounded():
    import casadi as ca

    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [x, y], [smooth_inf_norm(x, y, 0.05)])
    rng = np.random.default_rng(0)
    for dx, dy in rng.uniform(-10, 10, size=(200, 2)):
        err = float(f(dx, dy)) - max(abs(dx), abs(dy))
        assert 0.0 <= err <= 1.5 * 0.05 + 1e-12
    # The bound is reached at the origin, sqrt(eps^2) + sqrt(eps^2) + eps over 2 = 1.5 eps, and
    # far out along the diagonal the error is eps / 2 (both smoothed |.| agree).
    assert float(f(0.0, 0.0)) == pytest.approx(1.5 * 0.05, abs=1e-12)
    assert float(f(-8.0, 8.0)) - 8.0 == pytest.approx(0.025, abs=1e-3)  # 1 mm


def test_leader_moves_along_reference_within_bounds():
    ctrl = leader()
    s0 = np.array([10.0, 10.0, 6.0])
    u_seq = []
    for _ in range(30):
        ref = np.array([[12.0 + 0.07 * k, 10.0] for k in range(1, 6)])
        p = ctrl.parameters(9.0, np.array([1.5, 5.0, 0.001, 0.001]), path_ref=ref)
        u, ok = ctrl.compute(s0, p)
        assert ok
        u_seq.append(u)
        s0 = s0 + 0.1 * u
    u_seq = np.array(u_seq)
    assert np.all(np.abs(u_seq[:, :2]) <= 0.7 + 1e-6)  # (4.6), leader
    assert np.all(np.abs(u_seq[:, 2]) <= 0.1 + 1e-6)
    du = np.diff(np.vstack([np.zeros(3), u_seq]), axis=0)
    assert np.all(np.abs(du) <= 0.1 + 1e-6)  # (4.7)
    assert u_seq[-1, 0] == pytest.approx(0.7, abs=1e-3)  # heads for the reference at full speed
    assert u_seq[-1, 2] == pytest.approx(0.1, abs=1e-3)  # climbs towards z_ref = 9 m


def test_leader_in_recovery_brakes_to_a_stop():
    ctrl = leader()
    s0 = np.array([10.0, 10.0, 6.0])
    ref = np.array([[20.0, 10.0]] * 5)
    for _ in range(20):  # accelerate in tracking
        u, _ = ctrl.compute(s0, ctrl.parameters(6.0, np.array([1.5, 5, 1e-3, 1e-3]), path_ref=ref))
    assert np.linalg.norm(u[:2]) > 0.5
    for _ in range(60):  # J_1,S (4.16): no path term
        u, _ = ctrl.compute(
            s0, ctrl.parameters(6.0, np.array([0.0, 0.5, 1e-3, 1e-3]), path_ref=ref)
        )
    assert np.linalg.norm(u[:2]) < 0.02  # 2 cm/s: stopped, waiting for the followers


@pytest.mark.parametrize("backend", ["rti", "exact"])
def test_follower_respects_collision_constraint(backend):
    """A follower pulled by J_l towards a leader it must keep 2 R_safe = 4 m from."""
    ctrl = follower(backend)
    s = np.array([20.0, 10.0, 6.0])
    others = static_others([[10.0, 10.0, 6.0], [40.0, 40.0, 6.0], [40.0, 60.0, 6.0]])
    dmin = np.inf
    for _ in range(200):
        u, ok = ctrl.compute(s, follower_params(ctrl, others))
        assert ok
        s = s + 0.1 * u
        dmin = min(dmin, np.linalg.norm(s[:2] - others[0, 0, :2]))
    assert dmin >= 4.0 - 1e-3
    # It climbs to z_ref = 7 m, so the target inf-distance of (4.15) is r (R_i + R_1) =
    # 0.4 (7 + 6) = 5.2 m > 4 m: it settles there (to 5 cm), not closer.
    assert s[2] == pytest.approx(7.0, abs=1e-3)
    assert np.max(np.abs(s[:2] - others[0, 0, :2])) == pytest.approx(0.4 * (s[2] + 6.0), abs=0.05)


def test_rti_and_exact_agree_on_one_solve():
    """From a converged RTI sequence the single QP and IPOPT give the same input (1 mm/s)."""
    others = static_others([[10.0, 10.0, 6.0], [16.0, 16.0, 7.0], [4.0, 16.0, 5.0]])
    s = np.array([14.0, 9.0, 6.0])
    rti, exact = follower("rti"), follower("exact")
    for _ in range(40):  # same closed loop, let both settle
        u_r, _ = rti.compute(s, follower_params(rti, others))
        u_e, _ = exact.compute(s, follower_params(exact, others))
        s = s + 0.1 * u_e
    assert_allclose(u_r, u_e, atol=1e-3)


class _FailingSolver:
    def solve(self, w0, p):
        return SolveResult(w=np.asarray(w0), success=False, status="forced failure")


def test_failed_solve_falls_back_to_shifted_plan_then_brakes():
    """The one fallback policy (`controllers.mpc`): the shifted previous plan while it lasts
    (N_c inputs), then braking towards hover within the rate bound (4.7)."""
    ctrl = leader()
    s0 = np.array([10.0, 10.0, 6.0])
    ref = np.array([[20.0, 10.0]] * 5)
    p = ctrl.parameters(6.0, np.array([1.5, 5, 1e-3, 1e-3]), path_ref=ref)
    for _ in range(10):
        u, _ = ctrl.compute(s0, p)
    planned_next = ctrl.planned_inputs()[1].copy()
    ctrl.mpc.backend._solver = _FailingSolver()  # the condensed NLP's solver
    u1, ok1 = ctrl.compute(s0, p)
    assert not ok1
    assert_allclose(u1, planned_next)  # the shifted previous plan
    inputs = [ctrl.compute(s0, p)[0] for _ in range(15)]
    assert ctrl.mpc.failures_in_a_row == 16
    # After the plan is used up the agent brakes within |du| <= 0.1 and ends hovering.
    du = np.diff(np.vstack([u1, inputs]), axis=0)
    assert np.all(np.abs(du) <= 0.1 + 1e-12)
    assert_allclose(inputs[-1], 0.0, atol=1e-12)
    ctrl.reset()
    assert ctrl.mpc.failures_in_a_row == 0


def test_rti_iterated_converges_to_the_exact_nlp_solution():
    """SQP iterations of the RTI backend reach IPOPT's optimum of the same follower NLP."""
    from mascot.controllers.nmpc import ExactSolver, RtiSolver
    from mascot.testing import check_backends_agree

    ctrl = follower()
    others = static_others([[10.0, 10.0, 6.0], [16.0, 16.0, 7.0], [4.0, 16.0, 5.0]])
    stage = follower_params(ctrl, others)
    problem = condense(ctrl.ocp).problem
    p = np.concatenate([[14.0, 9.0, 6.0], np.zeros(3), stage.ravel()])  # x0 = (s0, u_prev)
    w = check_backends_agree(problem, RtiSolver, ExactSolver, np.zeros(problem.n_w), p)
    assert np.all(np.abs(w[:2]) <= 1.0 + 1e-6)


@pytest.mark.parametrize("levenberg_marquardt", [0.01, 0.1])
def test_the_damped_rti_converges_to_the_same_optimum(levenberg_marquardt):
    """The proximal term lambda/2 ||w - w0||^2 (`nmpc.levenberg_marquardt`) only damps the
    step: iterated, the damped RTI still reaches IPOPT's optimum of the undamped NLP; and one
    damped step moves less from the warm start than the full one."""
    import functools

    from mascot.controllers.nmpc import ExactSolver, RtiSolver
    from mascot.testing import check_backends_agree

    ctrl = follower()
    others = static_others([[10.0, 10.0, 6.0], [16.0, 16.0, 7.0], [4.0, 16.0, 5.0]])
    problem = condense(ctrl.ocp).problem
    p = np.concatenate([[14.0, 9.0, 6.0], np.zeros(3), follower_params(ctrl, others).ravel()])
    damped = functools.partial(RtiSolver, levenberg_marquardt=levenberg_marquardt)
    w0 = np.zeros(problem.n_w)
    check_backends_agree(problem, damped, ExactSolver, w0, p, iterations=200)
    full_step = RtiSolver(problem).solve(w0, p).w
    damped_step = damped(problem).solve(w0, p).w
    assert np.linalg.norm(damped_step - w0) < np.linalg.norm(full_step - w0)
