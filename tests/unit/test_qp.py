"""The dense QP solvers of the RTI backend (mascot.controllers.qp)."""

import numpy as np
import pytest

from mascot.controllers.qp import DaqpQp, PiqpQp, implied_by_box


def random_qp(rng, n=12, m=30):
    """A strictly convex QP with an input box, rows of both kinds (some far from the box, so
    it implies them) and an unbounded column, like the slacks of a soft constraint."""
    J = rng.normal(size=(2 * n, n))
    P = J.T @ J + 1e-3 * np.eye(n)
    c = rng.normal(size=n)
    G = rng.normal(size=(m, n))
    x_l, x_u = -np.ones(n), np.ones(n)
    x_u[-1] = np.inf  # a slack: bounded below only
    G[:, -1] = np.abs(G[:, -1])
    reach = np.abs(G[:, :-1]).sum(axis=1)
    h_l = np.where(rng.random(m) < 0.5, -reach - 1.0, rng.normal(size=m))  # half implied
    two_sided = rng.random(m) < 0.2  # w = 0 meets them: the QP stays feasible
    G[two_sided, -1] = 0.0
    h_l[two_sided] = np.minimum(h_l[two_sided], 0.0)
    h_u = np.where(two_sided, np.maximum(h_l, 0.0) + 1.0 + rng.random(m), np.inf)
    return P, c, G, h_l, h_u, x_l, x_u


def test_implied_rows_hold_at_every_corner_of_the_box():
    rng = np.random.default_rng(1)
    for _ in range(20):
        _, _, G, h_l, h_u, x_l, x_u = random_qp(rng)
        implied = implied_by_box(G, h_l, h_u, x_l, x_u)
        assert implied.any() and not implied.all()
        corners = np.where(rng.random((500, len(x_l))) < 0.5, x_l, np.minimum(x_u, 1e3))
        rows = corners @ G.T
        assert np.all(rows[:, implied] >= h_l[implied])
        assert np.all(rows[:, implied] <= h_u[implied])


def test_a_row_on_an_unbounded_direction_is_never_implied():
    G = np.array([[1.0, -1e-12]])  # w_1 unbounded above: G w has no lower bound
    implied = implied_by_box(
        G, np.array([-5.0]), np.array([np.inf]), np.zeros(2), np.array([1.0, np.inf])
    )
    assert not implied[0]


@pytest.mark.parametrize("seed", range(10))
def test_daqp_in_the_factored_variables_matches_piqp(seed):
    """Solving in z = L'w with the implied rows left out gives the QP's minimiser (piqp on the
    whole problem; tolerance: piqp's 1e-8), warm start after warm start."""
    rng = np.random.default_rng(seed)
    daqp, piqp = DaqpQp(), PiqpQp()
    qp = random_qp(rng)
    for _ in range(3):
        x, status = daqp.solve(*qp)
        y, _ = piqp.solve(*qp)
        assert x is not None, status
        np.testing.assert_allclose(x, y, atol=1e-6)
        qp = (qp[0], qp[1] + 0.1 * rng.normal(size=len(qp[1])), *qp[2:])
