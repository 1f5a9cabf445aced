"""The ch. 6 local NMPC in stage form (controllers.formation_dmpc) and its condensed solvers
(controllers.ocp, controllers.qp): one statement, backends that agree, constraints that hold."""

import numpy as np
import pytest

from mascot.controllers.formation_dmpc import FAR_M, DmpcSettings, StageParams, dmpc_ocp
from mascot.controllers.nmpc import RtiSolver
from mascot.controllers.ocp import OcpSolver, condense
from mascot.models.dynamics import VelocityLag

TABLE_6_2 = dict(
    horizon=20, model=VelocityLag(ts=0.1, tau=0.3), v_max=1.0, z_min=0.5, z_max=5.0, q_p=5.0,
    q_v=2.0, r=1.0, s=5.0, gamma_e=5.0, w_xy=10.0, w_z=2.0, w_cov=5.0, w_bw=1000.0, alpha_b=0.05,
    z_cov=5.0,
    collision_l1=1000.0, collision_l2=1000.0,
)  # fmt: skip
H = 20


def settings(k: int, bandwidth_aware: bool = False) -> DmpcSettings:
    return DmpcSettings(neighbours=k, bandwidth_aware=bandwidth_aware, **TABLE_6_2)


def params(k: int, *, t0: float = 0.0, ref_y: float = 0.0, others_y=None, b: float = 0.8):
    t = t0 + 0.1 * np.arange(H + 1)
    ref = np.column_stack([0.7 * t, np.full(H + 1, ref_y), np.full(H + 1, 2.5)])
    ys = [2.5 * (j + 1) for j in range(k)] if others_y is None else others_y
    others = np.stack([np.column_stack([0.7 * t, np.full(H + 1, y), np.full(H + 1, 2.5)])
                       for y in ys])  # fmt: skip
    return StageParams(k).pack(ref, 0 * ref, 3.0, b, 2.0, others)


def test_the_condensed_prediction_is_the_plant_model():
    """The states the NLP predicts are the velocity-lag model (6.4) the plant integrates."""
    ocp = dmpc_ocp(settings(2))
    _, trajectory, _ = condense(ocp)
    rng = np.random.default_rng(0)
    x0 = np.concatenate([rng.uniform(-5, 5, 6), rng.uniform(-1, 1, 3)])
    u = rng.uniform(-1, 1, (H, 3))
    w = np.concatenate([u.ravel(), np.zeros(ocp.n_h)])
    P = np.concatenate([x0, params(2).ravel()])
    predicted = np.asarray(trajectory(w, P)).T
    model, x = VelocityLag(0.1, 0.3), x0[:6]
    for k in range(H):
        x = model.step(x, u[k])
        np.testing.assert_allclose(predicted[k + 1, :6], x, atol=1e-12)
        np.testing.assert_array_equal(predicted[k + 1, 6:], u[k])  # u_prev augmentation


@pytest.mark.parametrize("bandwidth_aware", [False, True])
def test_rti_converges_to_the_exact_solution(bandwidth_aware):
    """The RTI iterated at fixed parameters reaches the NLP's minimiser IPOPT finds: one
    problem, two backends (positions within 1e-5 m)."""
    ocp = dmpc_ocp(settings(2, bandwidth_aware))
    x0 = np.array([0.0, 0.5, 2.5, 0.3, 0.0, 0.0, 0.3, 0.0, 0.0])
    p = params(2, others_y=[2.3, -2.2])  # both neighbours close: the constraints bind
    rti, exact = OcpSolver(ocp, "rti"), OcpSolver(ocp, "exact")
    for _ in range(30):
        rti._shifted = lambda: rti._w  # iterate in place (no shift between calls)
        a = rti.solve(x0, p)
    b = exact.solve(x0, p)
    assert a.success and b.success
    np.testing.assert_allclose(a.states[:, :3], b.states[:, :3], atol=1e-5)
    np.testing.assert_allclose(a.inputs, b.inputs, atol=1e-4)


def test_daqp_and_piqp_give_the_same_qp_solution():
    ocp = dmpc_ocp(settings(7, True))
    problem, _, _ = condense(ocp)
    P = np.concatenate([[0.0, 0.0, 2.5, 0.5, 0, 0, 0.5, 0, 0], params(7).ravel()])
    w0 = np.zeros(problem.n_w)
    a = RtiSolver(problem, qp="daqp").solve(w0, P)
    b = RtiSolver(problem, qp="piqp").solve(w0, P)
    assert a.success and b.success
    np.testing.assert_allclose(a.w, b.w, atol=1e-5)  # piqp's stopping tolerance


def test_collision_constraint_holds_when_it_can():
    """A reference on top of a neighbour: the plan stops d_min = 2 m short of it (6.12),
    with zero slack since keeping the distance is feasible."""
    ocp = dmpc_ocp(settings(1))
    solver = OcpSolver(ocp, "rti")
    x = np.array([0.0, 0.0, 2.5, 0, 0, 0, 0, 0, 0])
    t = 0.1 * np.arange(H + 1)
    still = np.tile([3.0, 0.0, 2.5], (H + 1, 1))
    model = VelocityLag(0.1, 0.3)
    closest = np.inf
    for _ in range(80):
        p = StageParams(1).pack(still, 0 * still, 2.5, 1.0, 2.0, still[None])
        sol = solver.solve(x, p)
        x = np.concatenate([model.step(x[:6], sol.inputs[0]), sol.inputs[0]])
        closest = min(closest, np.linalg.norm(x[:3] - still[0]))
    assert t[-1] > 0 and closest >= 2.0 - 1e-6  # the QP's tolerance, not a physical margin
    assert np.linalg.norm(x[:3] - still[0]) == pytest.approx(2.0, abs=0.05)


def test_absent_neighbours_do_not_constrain():
    """A neighbour slot filled with FAR_M leaves the plan as if the slot did not exist."""
    x0 = np.array([0.0, 0.0, 2.5, 0.2, 0, 0, 0.2, 0, 0])
    t = 0.1 * np.arange(H + 1)
    ref = np.column_stack([0.7 * t, np.zeros(H + 1), np.full(H + 1, 2.5)])
    near = np.column_stack([0.7 * t, np.full(H + 1, 2.5), np.full(H + 1, 2.5)])
    one = OcpSolver(dmpc_ocp(settings(1)), "rti").solve(
        x0, StageParams(1).pack(ref, 0 * ref, 2.5, 1.0, 2.0, near[None])
    )
    two = OcpSolver(dmpc_ocp(settings(2)), "rti").solve(
        x0,
        StageParams(2).pack(
            ref, 0 * ref, 2.5, 1.0, 2.0, np.stack([near, np.full_like(near, FAR_M)])
        ),
    )
    np.testing.assert_allclose(one.states, two.states, atol=1e-8)


def test_inputs_respect_the_velocity_bound():
    ocp = dmpc_ocp(settings(2))
    x0 = np.array([0.0, 0.0, 2.5, 0, 0, 0, 0, 0, 0])
    sol = OcpSolver(ocp, "rti").solve(x0, params(2, ref_y=-30.0))  # far: the bound saturates
    assert sol.success
    assert np.abs(sol.inputs).max() <= 1.0 + 1e-9
    assert np.abs(sol.inputs[:, 1]).max() > 0.99


def test_bandwidth_constraint_pulls_altitude_down():
    """(6.11): with b = 0.2 the altitude alpha_b z^2 <= b allows is 2 m. Hovering, the
    bandwidth-aware agent settles where the three altitude terms of (6.10) balance,
    w_z (z - H(b))^2 + w_cov (z - z_cov)^2 + w_bw max(0, alpha_b z^2 - b)^2, near 2 m rather
    than at the 5 m coverage altitude it is also drawn to."""
    from scipy.optimize import minimize_scalar

    def static(z):
        return (
            2.0 * (z - 0.5) ** 2 + 5.0 * (z - 5.0) ** 2 + 1000.0 * max(0, 0.05 * z * z - 0.2) ** 2
        )

    z_star = minimize_scalar(static, bounds=(0.5, 5.0), method="bounded").x
    ocp = dmpc_ocp(settings(1, True))
    solver = OcpSolver(ocp, "rti")
    model = VelocityLag(0.1, 0.3)
    x = np.array([0.0, 0.0, 4.0, 0, 0, 0, 0, 0, 0])
    hold = np.tile([0.0, 0.0, 4.0], (H + 1, 1))
    for _ in range(100):
        p = StageParams(1).pack(hold, 0 * hold, 0.5, 0.2, 2.0, np.full((1, H + 1, 3), FAR_M))
        u = solver.solve(x, p).inputs[0]
        x = np.concatenate([model.step(x[:6], u), u])
    assert 2.0 < z_star < 2.3
    assert x[2] == pytest.approx(z_star, abs=0.01)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="horizon"):
        dmpc_ocp(DmpcSettings(**{**TABLE_6_2, "horizon": 0}, neighbours=1, bandwidth_aware=False))
    with pytest.raises(ValueError, match="weights"):
        dmpc_ocp(DmpcSettings(**{**TABLE_6_2, "q_p": -1.0}, neighbours=1, bandwidth_aware=False))


def test_hard_state_boxes_of_the_stage_form_hold_in_the_condensed_plan():
    """StageOcp's idxbx rows become constraints on every predicted stage: a reference 2 m
    below a hard floor at 2.4 m leaves the whole plan on the floor, not below it."""
    from dataclasses import replace

    ocp = replace(dmpc_ocp(settings(1)), idxbx=(2,), lbx=np.array([2.4]), ubx=np.array([9.0]))
    x0 = np.array([0.0, 0.0, 2.5, 0, 0, 0, 0, 0, 0])
    low = np.tile([0.0, 0.0, 0.5], (H + 1, 1))
    sol = OcpSolver(ocp, "rti").solve(
        x0, StageParams(1).pack(low, 0 * low, 0.5, 1.0, 2.0, np.full((1, H + 1, 3), FAR_M))
    )
    assert sol.success
    assert sol.states[1:, 2].min() >= 2.4 - 1e-8  # the QP's tolerance
    assert sol.states[1:, 2].min() < 2.41  # and it does go down to it
