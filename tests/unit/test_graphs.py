"""Graph theory, consensus and formation of thesis Sec. 2.2 and the actuation graph of Sec. 4.4."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import connected_components

from mascot.communication.graphs import (
    actuation_graph,
    adjacency_from_edges,
    complete_graph,
    consensus_rhs,
    degree_matrix,
    formation_rhs,
    is_connected,
    laplacian,
    line_graph,
    max_consensus_step,
    max_degree,
    ring_graph,
    simulate_consensus,
    star_graph,
)
from mascot.errors import ConfigError

# Fig. 2.2.1 (0-based): agent 0 exchanges information with agents 1 and 2.
EXAMPLE_EDGES = [(0, 1), (0, 2)]
EXAMPLE_X0 = np.array([[0.0, 0.0], [4.0, 1.0], [-1.0, 5.0]])


def edge_count(A: np.ndarray) -> int:
    return int(np.count_nonzero(np.triu(A)))


@st.composite
def undirected_graphs(draw, min_n: int = 1, max_n: int = 8, connected: bool = False):
    """Random undirected 0/1 adjacency; `connected` adds the path 0-1-...-(n-1)."""
    n = draw(st.integers(min_n, max_n))
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    edges = [p for p in pairs if draw(st.booleans())]
    if connected:
        edges += [(i, i + 1) for i in range(n - 1)]
    return adjacency_from_edges(n, edges)


def test_three_agent_example_matrices_match_thesis():
    A = adjacency_from_edges(3, EXAMPLE_EDGES)
    np.testing.assert_array_equal(A, [[0, 1, 1], [1, 0, 0], [1, 0, 0]])
    np.testing.assert_array_equal(degree_matrix(A), np.diag([2, 1, 1]))
    L = laplacian(A)
    np.testing.assert_array_equal(L, [[2, -1, -1], [-1, 1, 0], [-1, 0, 1]])
    # The printed state matrix of dX/dt for the example is -L (Eq. (2.4)).
    np.testing.assert_array_equal(-L, [[-2, 1, 1], [1, -1, 0], [1, 0, -1]])
    np.testing.assert_array_equal(consensus_rhs(EXAMPLE_X0, A), -L @ EXAMPLE_X0)


def test_three_agent_example_reaches_average():
    A = adjacency_from_edges(3, EXAMPLE_EDGES)
    average = EXAMPLE_X0.mean(axis=0)
    # Continuous time: eig(L) = {0, 1, 3}, so the error decays like exp(-t); at t = 40 it is
    # ~1e-17 of the initial spread, hence an absolute tolerance of 1e-12 (round-off only).
    X_t = scipy.linalg.expm(-laplacian(A) * 40.0) @ EXAMPLE_X0
    np.testing.assert_allclose(X_t, np.tile(average, (3, 1)), atol=1e-12)
    # Discrete time: ts = 0.5 gives eig(I - ts L) = {1, 0.5, -0.5}; 0.5**80 ~ 1e-24.
    X = simulate_consensus(EXAMPLE_X0, A, ts=0.5, steps=80)
    assert X.shape == (81, 3, 2)
    np.testing.assert_array_equal(X[0], EXAMPLE_X0)
    np.testing.assert_allclose(X[-1], np.tile(average, (3, 1)), atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(undirected_graphs())
def test_laplacian_properties(A):
    L = laplacian(A)
    np.testing.assert_array_equal(L, L.T)
    np.testing.assert_array_equal(L.sum(axis=1), 0.0)
    lam = np.linalg.eigvalsh(L)
    # Integer Laplacians with n <= 8: the algebraic connectivity of a connected graph is at least
    # 4 / (n * diam) >= 1/16, so 1e-9 separates true zeros from round-off with a wide margin.
    assert lam.min() >= -1e-9
    n_zero = int(np.sum(np.abs(lam) < 1e-9))
    n_components, _ = connected_components(A, directed=False)
    assert n_zero == n_components
    assert is_connected(A) == (n_components == 1)
    if A.shape[0] > 1:
        assert is_connected(A) == (lam[1] > 1e-9)


@settings(max_examples=100, deadline=None)
@given(undirected_graphs(), st.integers(0, 2**32 - 1), st.floats(0.05, 0.95))
def test_discrete_consensus_preserves_average(A, seed, fraction):
    X0 = np.random.default_rng(seed).normal(size=(A.shape[0], 3))
    ts = min(fraction * max_consensus_step(A), 1.0)  # edgeless graphs have an infinite bound
    X = simulate_consensus(X0, A, ts=ts, steps=50)
    # 1^T L = 0 for undirected graphs, so the mean is invariant up to round-off (states ~ 1).
    np.testing.assert_allclose(X.mean(axis=1), np.tile(X0.mean(axis=0), (51, 1)), atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(undirected_graphs(min_n=2, max_n=6, connected=True), st.integers(0, 2**32 - 1))
def test_formation_converges_to_shape_up_to_translation(A, seed):
    rng = np.random.default_rng(seed)
    n = A.shape[0]
    P = rng.uniform(-5.0, 5.0, size=(n, 2))
    offsets = P[:, None, :] - P[None, :, :]  # d_ij = P_i - P_j
    X = rng.uniform(-10.0, 10.0, size=(n, 2))
    X0 = X.copy()
    np.testing.assert_allclose(formation_rhs(X, A, offsets), consensus_rhs(X - P, A), atol=1e-12)
    ts = 0.5 * max_consensus_step(A)
    # Per-step contraction <= 1 - lambda_2 / lambda_max <= 1 - (1/9) / 6 for n <= 6, so 3000
    # forward-Euler steps shrink the error by < 1e-20; 1e-8 m is a round-off-level tolerance.
    for _ in range(3000):
        X = X + ts * formation_rhs(X, A, offsets)
    # The mean of X - P is invariant, so the translation is the initial one.
    translation = (X0 - P).mean(axis=0)
    np.testing.assert_allclose(X - P, np.tile(translation, (n, 1)), atol=1e-8)
    np.testing.assert_allclose(formation_rhs(X, A, offsets), 0.0, atol=1e-8)


@pytest.mark.parametrize("n", [2, 3, 5, 8])
def test_actuation_graph(n):
    star = actuation_graph(n)
    np.testing.assert_array_equal(star, actuation_graph(n, kind="star"))
    assert edge_count(star) == n - 1
    assert np.all(star[0, 1:] == 1) and np.all(star[1:, 0] == 1)
    assert np.all(star[1:, 1:] == 0)
    assert is_connected(star)
    chain = actuation_graph(n, kind="star_chain")
    assert edge_count(chain) == (n - 1) + (n - 2)
    assert all(chain[i, i + 1] == 1 for i in range(1, n - 1))
    np.testing.assert_array_equal(chain, chain.T)
    assert is_connected(chain)


def test_builders():
    assert edge_count(complete_graph(5)) == 10
    assert max_degree(complete_graph(5)) == 4
    ring = ring_graph(5)
    assert edge_count(ring) == 5 and np.all(ring.sum(axis=1) == 2)
    line = line_graph(4)
    assert edge_count(line) == 3 and is_connected(line)
    star = star_graph(4, center=2)
    assert edge_count(star) == 3 and max_degree(star) == 3 and np.all(star[2, [0, 1, 3]] == 1)
    assert not is_connected(adjacency_from_edges(4, [(0, 1), (2, 3)]))


def test_directed_convention():
    # Edge (0, 1): information flows 0 -> 1, so agent 1 listens to agent 0: A[1, 0] = 1.
    A = adjacency_from_edges(2, [(0, 1)], directed=True)
    np.testing.assert_array_equal(A, [[0, 0], [1, 0]])
    np.testing.assert_array_equal(consensus_rhs(np.array([[1.0], [3.0]]), A), [[0.0], [-2.0]])
    assert is_connected(A)  # weakly connected


def test_step_bound():
    # Undirected: exactly 2 / lambda_max(L); the single edge has lambda_max = 2, D_max = 1.
    assert max_consensus_step(line_graph(2)) == pytest.approx(1.0)
    A = ring_graph(6)
    lam_max = np.linalg.eigvalsh(laplacian(A)).max()
    assert max_consensus_step(A) == pytest.approx(2.0 / lam_max)
    assert max_consensus_step(np.zeros((3, 3))) == np.inf


@pytest.mark.parametrize(
    ("n", "edges", "match"),
    [
        (3, [(1, 1)], "self loop"),
        (3, [(0, 3)], "outside"),
        (3, [(-1, 0)], "outside"),
        (0, [], "n must be >= 1"),
    ],
)
def test_bad_edges_raise(n, edges, match):
    with pytest.raises(ConfigError, match=match):
        adjacency_from_edges(n, edges)


def test_bad_inputs_raise():
    with pytest.raises(ConfigError, match="one of"):
        actuation_graph(4, kind="ring")
    with pytest.raises(ConfigError, match="n_agents >= 2"):
        actuation_graph(1)
    with pytest.raises(ConfigError, match="ring needs"):
        ring_graph(2)
    with pytest.raises(ConfigError, match="center"):
        star_graph(3, center=3)
    with pytest.raises(ConfigError, match="square"):
        laplacian(np.zeros((2, 3)))
    A = adjacency_from_edges(3, EXAMPLE_EDGES)
    bound = max_consensus_step(A)  # 2 / 3, exclusive (compared as computed, not as a literal)
    for ts in (0.0, -0.1, bound, 1.0):
        with pytest.raises(ConfigError, match="ts must be in"):
            simulate_consensus(EXAMPLE_X0, A, ts=ts, steps=1)
    # ts = 1/D_max is not enough for a single edge: the two agents would swap forever.
    edge = line_graph(2)
    assert max_consensus_step(edge) == pytest.approx(1.0 / max_degree(edge))
    with pytest.raises(ConfigError, match="ts must be in"):
        simulate_consensus(np.array([[0.0], [1.0]]), edge, ts=max_consensus_step(edge), steps=1)
    with pytest.raises(ConfigError, match="steps"):
        simulate_consensus(EXAMPLE_X0, A, ts=0.5, steps=-1)
    with pytest.raises(ConfigError, match="X0"):
        simulate_consensus(EXAMPLE_X0[:2], A, ts=0.5, steps=1)
    with pytest.raises(ConfigError, match="offsets"):
        formation_rhs(EXAMPLE_X0, A, np.zeros((3, 3, 3)))
