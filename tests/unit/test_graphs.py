"""Graph theory and consensus of thesis Sec. 2.2 and the actuation graph of Sec. 4.4.

Every expected value is independent of graphs.py: matrices written by hand (the thesis' Fig.
2.2.1 example among them), Laplacian spectra known in closed form, connectivity from scipy,
degrees and quadratic forms counted from the edge list, and the long-run behaviour consensus
theory predicts (the average for undirected graphs, the leader's state for a directed star).
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import connected_components

from mascot.communication.graphs import (
    actuation_graph,
    adjacency_from_edges,
    complete_graph,
    consensus_rhs,
    degree_matrix,
    is_connected,
    laplacian,
    line_graph,
    max_consensus_step,
    max_degree,
    ring_graph,
)
from mascot.errors import ConfigError

# Fig. 2.2.1 (0-based): agent 0 exchanges information with agents 1 and 2.
EXAMPLE_EDGES = [(0, 1), (0, 2)]
EXAMPLE_X0 = np.array([[0.0, 0.0], [4.0, 1.0], [-1.0, 5.0]])
EXAMPLE_AVERAGE = np.array([1.0, 2.0])  # ((0 + 4 - 1) / 3, (0 + 1 + 5) / 3)


def directed_edges(n: int, edges: list[tuple[int, int]]) -> np.ndarray:
    return adjacency_from_edges(n, edges, directed=True)


def iterate(X: np.ndarray, A: np.ndarray, ts: float, steps: int) -> np.ndarray:
    """X(k+1) = X(k) + ts U(X(k)): Eq. (2.4) sampled by forward Euler, after `steps` steps."""
    for _ in range(steps):
        X = X + ts * consensus_rhs(X, A)
    return X


def disagreement(X: np.ndarray) -> float:
    """Largest distance of an agent from the agents' mean, for (N, d) states."""
    return float(np.abs(X - X.mean(axis=0)).max())


@st.composite
def undirected_edge_lists(draw, min_n: int = 1, max_n: int = 8, connected: bool = False):
    """(n, edges): distinct unordered pairs, each written in a random orientation.

    `connected` first draws a random spanning tree (node k linked to some node before it).
    """
    n = draw(st.integers(min_n, max_n))
    pairs = {(i, j) for i in range(n) for j in range(i + 1, n) if draw(st.booleans())}
    if connected:
        pairs |= {(draw(st.integers(0, k - 1)), k) for k in range(1, n)}
    return n, [(j, i) if draw(st.booleans()) else (i, j) for i, j in sorted(pairs)]


@st.composite
def directed_edge_lists(draw, min_n: int = 2, max_n: int = 7):
    """(n, edges): distinct ordered pairs (i, j), i != j, information flowing i -> j."""
    n = draw(st.integers(min_n, max_n))
    pairs = [(i, j) for i in range(n) for j in range(n) if i != j]
    return n, [p for p in pairs if draw(st.booleans())]


# -- the thesis' three-agent example (Sec. 2.2.1-2.2.2) -------------------------------------


def test_three_agent_example_matrices_match_thesis():
    A = adjacency_from_edges(3, EXAMPLE_EDGES)
    np.testing.assert_array_equal(A, [[0, 1, 1], [1, 0, 0], [1, 0, 0]])
    np.testing.assert_array_equal(degree_matrix(A), np.diag([2, 1, 1]))
    np.testing.assert_array_equal(laplacian(A), [[2, -1, -1], [-1, 1, 0], [-1, 0, 1]])
    assert max_degree(A) == 2
    # Eq. (2.2) by hand: U_0 = (X_1 - X_0) + (X_2 - X_0), U_1 = X_0 - X_1, U_2 = X_0 - X_2.
    np.testing.assert_array_equal(consensus_rhs(EXAMPLE_X0, A), [[3, 6], [-4, -1], [1, -5]])
    # The characteristic polynomial of L is lam (lam - 1) (lam - 3).
    np.testing.assert_allclose(np.linalg.eigvalsh(laplacian(A)), [0, 1, 3], atol=1e-12)


def test_three_agent_example_discrete_consensus_reaches_average():
    A = adjacency_from_edges(3, EXAMPLE_EDGES)
    # One forward-Euler step X0 + 0.5 U(X0), with U from the hand computation above.
    X1 = iterate(EXAMPLE_X0, A, 0.5, 1)
    np.testing.assert_allclose(X1, [[1.5, 3.0], [2.0, 0.5], [-0.5, 2.5]], atol=1e-15)
    # eig(I - 0.5 L) = {1, 0.5, -0.5}: the spread shrinks by 0.5**80 ~ 1e-24 (round-off only).
    X = iterate(X1, A, 0.5, 79)
    np.testing.assert_allclose(X, np.tile(EXAMPLE_AVERAGE, (3, 1)), atol=1e-12)


# -- builders against hand-written matrices and closed-form spectra --------------------------


def test_builders_match_hand_written_matrices():
    np.testing.assert_array_equal(
        laplacian(line_graph(4)),
        [[1, -1, 0, 0], [-1, 2, -1, 0], [0, -1, 2, -1], [0, 0, -1, 1]],
    )
    np.testing.assert_array_equal(
        laplacian(ring_graph(5)),
        [
            [2, -1, 0, 0, -1],
            [-1, 2, -1, 0, 0],
            [0, -1, 2, -1, 0],
            [0, 0, -1, 2, -1],
            [-1, 0, 0, -1, 2],
        ],
    )
    np.testing.assert_array_equal(complete_graph(3), [[0, 1, 1], [1, 0, 1], [1, 1, 0]])
    assert max_degree(ring_graph(7)) == 2
    assert max_degree(complete_graph(6)) == 5


@pytest.mark.parametrize("n", [3, 4, 5, 6, 8])
def test_laplacian_spectra_of_standard_graphs(n):
    k = np.arange(n)
    known = {
        "path": (line_graph(n), 2 - 2 * np.cos(np.pi * k / n)),
        "ring": (ring_graph(n), 2 - 2 * np.cos(2 * np.pi * k / n)),
        "complete": (complete_graph(n), [0] + [n] * (n - 1)),
        "star": (actuation_graph(n), [0] + [1] * (n - 2) + [n]),
    }
    for name, (A, spectrum) in known.items():
        lam = np.linalg.eigvalsh(laplacian(A))
        np.testing.assert_allclose(lam, np.sort(spectrum), atol=1e-9, err_msg=name)


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7])
def test_step_bound_is_two_over_lambda_max(n):
    # lambda_max(L): n for the complete graph, 2 - 2 cos(2 pi floor(n/2) / n) for the ring
    # (4 for an even ring); a directed cycle has eigenvalues 1 - exp(2 pi i k / n), for which
    # 2 Re(lam) / |lam|^2 = 1 whatever k.
    assert max_consensus_step(complete_graph(n)) == pytest.approx(2 / n)
    ring_max = 4.0 if n % 2 == 0 else 2 - 2 * np.cos(2 * np.pi * (n // 2) / n)
    assert max_consensus_step(ring_graph(n)) == pytest.approx(2 / ring_max)
    cycle = directed_edges(n, [(i, (i + 1) % n) for i in range(n)])
    assert max_consensus_step(cycle) == pytest.approx(1.0)


def test_step_bound_special_cases():
    assert max_consensus_step(line_graph(2)) == pytest.approx(1.0)  # lambda_max = 2
    assert max_consensus_step(adjacency_from_edges(3, EXAMPLE_EDGES)) == pytest.approx(2 / 3)
    # A directed star from agent 0 has L eigenvalues {0, 1, ..., 1}.
    assert max_consensus_step(directed_edges(5, [(0, i) for i in range(1, 5)])) == pytest.approx(2)
    assert max_consensus_step(np.zeros((3, 3))) == np.inf


# -- invariants of undirected graphs ------------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(undirected_edge_lists(), st.integers(0, 2**32 - 1))
def test_laplacian_of_undirected_graphs(graph, seed):
    n, edges = graph
    A = adjacency_from_edges(n, edges)
    L = laplacian(A)
    np.testing.assert_array_equal(L, L.T)
    np.testing.assert_array_equal(L @ np.ones(n), 0.0)
    degree = Counter(node for edge in edges for node in edge)
    np.testing.assert_array_equal(np.diag(L), [degree[i] for i in range(n)])
    assert max_degree(A) == max(degree.values(), default=0)
    # x^T L x = sum over the edges of (x_i - x_j)^2: this fixes every entry of a symmetric L.
    x = np.random.default_rng(seed).normal(size=n)
    assert x @ L @ x == pytest.approx(sum((x[i] - x[j]) ** 2 for i, j in edges), abs=1e-9)
    lam = np.linalg.eigvalsh(L)
    # Integer Laplacians with n <= 8: the algebraic connectivity of a connected graph is at least
    # 4 / (n * diam) >= 1/16, so 1e-9 separates true zeros from round-off with a wide margin.
    assert lam.min() >= -1e-9
    n_components, _ = connected_components(A, directed=False)
    assert int(np.sum(np.abs(lam) < 1e-9)) == n_components
    assert is_connected(A) == (n_components == 1)
    if n > 1:
        assert is_connected(A) == (lam[1] > 1e-9)


@settings(max_examples=100, deadline=None)
@given(
    undirected_edge_lists(min_n=2, max_n=7, connected=True),
    st.integers(0, 2**32 - 1),
    st.floats(0.2, 0.95),
)
def test_consensus_below_the_bound_converges_to_the_average(graph, seed, fraction):
    A = adjacency_from_edges(*graph)
    X0 = np.random.default_rng(seed).normal(size=(A.shape[0], 3))
    X = iterate(X0, A, fraction * max_consensus_step(A), 4000)
    # 1^T L = 0, so the mean is invariant up to round-off (states ~ 1).
    np.testing.assert_allclose(X.mean(axis=0), X0.mean(axis=0), atol=1e-9)
    # Per step the spread shrinks by a factor <= max(0.9, 1 - 0.4 lambda_2 / lambda_max), and for
    # n <= 7 lambda_2 >= 4 / (n diam) >= 2/21 and lambda_max <= n, so the factor is <= 1 - 1/184:
    # 4000 steps leave < 4e-10 of an initial spread of a few units.
    np.testing.assert_allclose(X, np.tile(X0.mean(axis=0), (A.shape[0], 1)), atol=1e-8)


@settings(max_examples=100, deadline=None)
@given(undirected_edge_lists(min_n=2, max_n=7, connected=True), st.integers(0, 2**32 - 1))
def test_consensus_above_the_bound_diverges(graph, seed):
    A = adjacency_from_edges(*graph)
    X = np.random.default_rng(seed).normal(size=(A.shape[0], 2))
    ts = 1.1 * max_consensus_step(A)
    # The lambda_max mode of X(k+1) = X(k) + ts U(X(k)) is multiplied by 1 - 2.2 = -1.2 per
    # step: after 200 steps by 1.2**200 ~ 7e15.
    assert disagreement(iterate(X, A, ts, 200)) > 1e8 * disagreement(X)


# -- directed graphs: an edge (i, j) means that j listens to i ------------------------------


def test_directed_edge_means_the_receiver_listens():
    A = directed_edges(2, [(0, 1)])
    np.testing.assert_array_equal(A, [[0, 0], [1, 0]])
    np.testing.assert_array_equal(degree_matrix(A), np.diag([0, 1]))  # in-degrees
    np.testing.assert_array_equal(laplacian(A), [[0, 0], [-1, 1]])
    # Agent 0 hears nobody and keeps still; agent 1 moves towards agent 0.
    np.testing.assert_array_equal(consensus_rhs(np.array([[1.0], [3.0]]), A), [[0.0], [-2.0]])
    assert is_connected(A)  # weakly connected
    # Chain 0 -> 1 -> 2 with X = (0, 1, 3): U = (0, 0 - 1, 1 - 3).
    chain = directed_edges(3, [(0, 1), (1, 2)])
    np.testing.assert_array_equal(
        consensus_rhs(np.array([[0.0], [1.0], [3.0]]), chain), [[0], [-1], [-2]]
    )


@pytest.mark.parametrize("n", [2, 3, 6])
def test_directed_star_follows_the_leader(n):
    A = directed_edges(n, [(0, i) for i in range(1, n)])
    assert max_degree(A) == 1  # every follower hears one agent; the leader's out-degree is n-1
    X0 = np.arange(2.0 * n).reshape(n, 2) ** 2 - 5.0
    X = iterate(X0, A, 0.5, 100)
    # The leader hears nobody, so it stays put and every follower converges to it (0.5**100).
    np.testing.assert_array_equal(X[0], X0[0])
    np.testing.assert_allclose(X, np.tile(X0[0], (n, 1)), atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(directed_edge_lists(), st.integers(0, 2**32 - 1))
def test_directed_laplacian_counts_in_degrees(graph, seed):
    n, edges = graph
    A = directed_edges(n, edges)
    L = laplacian(A)
    in_degree = Counter(j for _, j in edges)
    np.testing.assert_array_equal(np.diag(L), [in_degree[j] for j in range(n)])
    np.testing.assert_array_equal(L @ np.ones(n), 0.0)
    assert max_degree(A) == max(in_degree.values(), default=0)
    # Agents that hear nobody never move, whatever the others do.
    X0 = np.random.default_rng(seed).normal(size=(n, 2))
    bound = max_consensus_step(A)
    X = iterate(X0, A, min(0.5 * bound, 1.0), 20)
    deaf = [j for j in range(n) if in_degree[j] == 0]
    np.testing.assert_array_equal(X[deaf], X0[deaf])  # their input is exactly 0 every step
    weakly, _ = connected_components(A, directed=True, connection="weak")
    assert is_connected(A) == (weakly == 1)


# -- the actuation graph of Sec. 4.4 -------------------------------------------------------


def test_actuation_graph_by_hand():
    np.testing.assert_array_equal(
        actuation_graph(4), [[0, 1, 1, 1], [1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]]
    )
    np.testing.assert_array_equal(
        actuation_graph(4, kind="star_chain"),
        [[0, 1, 1, 1], [1, 0, 1, 0], [1, 1, 0, 1], [1, 0, 1, 0]],
    )
    np.testing.assert_array_equal(actuation_graph(2), [[0, 1], [1, 0]])


@pytest.mark.parametrize("n", [2, 3, 5, 8])
def test_actuation_graph_edge_counts(n):
    star = actuation_graph(n)
    chain = actuation_graph(n, kind="star_chain")
    # Half the trace of L counts the edges: N - 1 (a tree) and 2N - 3.
    assert np.trace(laplacian(star)) == 2 * (n - 1)
    assert np.trace(laplacian(chain)) == 2 * (2 * n - 3)
    assert is_connected(star) and is_connected(chain)
    assert max_degree(star) == n - 1  # the leader hears every follower


# -- bad input ---------------------------------------------------------------------------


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
    with pytest.raises(ConfigError, match="square"):
        laplacian(np.zeros((2, 3)))


def test_one_over_d_max_is_outside_the_bound_of_a_single_edge():
    # ts = 1/D_max is not enough for a single edge: the two agents swap places forever.
    edge = line_graph(2)
    X = np.array([[0.0], [1.0]])
    swapped = X + 1.0 * consensus_rhs(X, edge)
    np.testing.assert_array_equal(swapped, [[1.0], [0.0]])
    np.testing.assert_array_equal(swapped + 1.0 * consensus_rhs(swapped, edge), X)
    assert max_consensus_step(edge) == 1.0  # an exclusive bound: ts = 1 is outside
