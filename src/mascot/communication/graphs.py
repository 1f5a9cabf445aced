"""Communication graphs and consensus (thesis Sec. 2.2) and the actuation graph (Sec. 4.4).

Conventions
-----------
Agents are indexed ``0 .. N-1`` (the thesis counts from 1); agent 0 is the leader.
An edge ``(i, j)`` means that information flows from agent ``i`` to agent ``j`` (Sec. 2.2.1).
The neighbours of ``j`` are the agents it receives from, ``N_j = {i : (i, j) in E}``, and row
``j`` of the adjacency matrix lists them: ``A[j, i] = 1``. This is the transpose of the literal
printed definition ``a_ij = 1 : (v_i, v_j) in E``, but it is the reading under which the sum of
Eq. (2.2) runs along row ``i`` of ``A``; both coincide for undirected graphs. Degrees are row
sums (in-degrees) and ``L = D - A``, so that ``dX/dt = -L X`` is Eq. (2.4) for either kind.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from mascot.errors import ConfigError

__all__ = [
    "actuation_graph",
    "adjacency_from_edges",
    "complete_graph",
    "consensus_rhs",
    "degree_matrix",
    "is_connected",
    "laplacian",
    "line_graph",
    "max_consensus_step",
    "max_degree",
    "ring_graph",
]

ACTUATION_KINDS = ("star", "star_chain")


def _as_adjacency(A: np.ndarray) -> np.ndarray:
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ConfigError(f"adjacency matrix must be square (N, N), got shape {A.shape}")
    return A


def adjacency_from_edges(
    n: int, edges: Iterable[tuple[int, int]], *, directed: bool = False
) -> np.ndarray:
    """Adjacency matrix of a graph on ``n`` nodes from its edge list (Sec. 2.2.1).

    Parameters
    ----------
    n : number of nodes, ``n >= 1``
    edges : pairs ``(i, j)`` of 0-based indices; information flows from ``i`` to ``j``
    directed : if False every edge is used in both directions

    Returns
    -------
    A : (n, n) float array of 0/1, ``A[j, i] = 1`` for the edge ``(i, j)``: row ``j`` lists the
        agents that ``j`` listens to (see the module docstring).
    """
    if n < 1:
        raise ConfigError(f"graph size n must be >= 1, got {n}")
    A = np.zeros((n, n))
    for i, j in edges:
        if not (0 <= i < n and 0 <= j < n):
            raise ConfigError(f"edge ({i}, {j}) has a node index outside 0..{n - 1}")
        if i == j:
            raise ConfigError(f"edge ({i}, {j}) is a self loop, which is not allowed")
        A[j, i] = 1.0
        if not directed:
            A[i, j] = 1.0
    return A


def complete_graph(n: int) -> np.ndarray:
    """(n, n) adjacency of the fully connected undirected graph."""
    return adjacency_from_edges(n, [(i, j) for i in range(n) for j in range(i + 1, n)])


def ring_graph(n: int) -> np.ndarray:
    """(n, n) adjacency of the undirected cycle ``0-1-...-(n-1)-0``, ``n >= 3``."""
    if n < 3:
        raise ConfigError(f"a ring needs n >= 3 nodes, got {n}")
    return adjacency_from_edges(n, [(i, (i + 1) % n) for i in range(n)])


def line_graph(n: int) -> np.ndarray:
    """(n, n) adjacency of the undirected path ``0-1-...-(n-1)`` (a tree)."""
    return adjacency_from_edges(n, [(i, i + 1) for i in range(n - 1)])


def actuation_graph(n_agents: int, kind: str = "star") -> np.ndarray:
    """Undirected actuation graph of Sec. 4.4 / Fig. 4.4.1, agent 0 being the leader.

    Parameters
    ----------
    n_agents : number of agents, ``>= 2``
    kind : ``"star"``: every follower linked to the leader, the minimum ``N-1`` edges with a
        direct connection to the leader for all agents (our reading of Fig. 4.4.1);
        ``"star_chain"``: the star plus the chain ``1-2-...-(N-1)`` among the followers
        (``2N-3`` edges).

    Returns
    -------
    A : (N, N) symmetric 0/1 adjacency; row ``i`` is the neighbour set used in J_f, Eq. (4.18).
    """
    if n_agents < 2:
        raise ConfigError(f"actuation graph needs n_agents >= 2, got {n_agents}")
    if kind not in ACTUATION_KINDS:
        raise ConfigError(f"actuation graph kind must be one of {ACTUATION_KINDS}, got {kind!r}")
    edges = [(0, i) for i in range(1, n_agents)]
    if kind == "star_chain":
        edges += [(i, i + 1) for i in range(1, n_agents - 1)]
    return adjacency_from_edges(n_agents, edges)


def degree_matrix(A: np.ndarray) -> np.ndarray:
    """(N, N) diagonal degree matrix ``D_ii = sum_j a_ij`` (in-degree, row sums), Sec. 2.2.1."""
    return np.diag(_as_adjacency(A).sum(axis=1))


def laplacian(A: np.ndarray) -> np.ndarray:
    """(N, N) graph Laplacian ``L = D - A`` (Sec. 2.2.1); its rows sum to zero."""
    A = _as_adjacency(A)
    return degree_matrix(A) - A


def max_degree(A: np.ndarray) -> float:
    """Largest (in-)degree ``D_max = max_i sum_j a_ij`` of the (N, N) adjacency ``A``."""
    return float(_as_adjacency(A).sum(axis=1).max())


def is_connected(A: np.ndarray) -> bool:
    """Whether the graph of the (N, N) adjacency ``A`` is connected.

    Edge directions are ignored, so for a directed graph this is *weak* connectivity.
    """
    A = _as_adjacency(A)
    linked = (A != 0) | (A.T != 0)
    seen = np.zeros(A.shape[0], dtype=bool)
    seen[0] = True
    stack = [0]
    while stack:
        new = np.flatnonzero(linked[stack.pop()] & ~seen)
        seen[new] = True
        stack.extend(new.tolist())
    return bool(seen.all())


def consensus_rhs(X: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Consensus input ``U_i = sum_j a_ij (X_j - X_i)``, Eqs. (2.2)-(2.3).

    Parameters
    ----------
    X : (N, d) agent states
    A : (N, N) adjacency, row ``i`` = agents that ``i`` listens to

    Returns
    -------
    U : (N, d), equal to ``-L X`` (Eq. (2.4))
    """
    return -laplacian(A) @ np.asarray(X, dtype=float)


def max_consensus_step(A: np.ndarray) -> float:
    """Supremum of the sampling times for which the discrete consensus iteration converges.

    ``X(k+1) = (I - ts L) X(k)`` converges iff every non-zero eigenvalue ``lam`` of ``L`` gives
    ``|1 - ts lam| < 1``, i.e. ``ts < 2 Re(lam) / |lam|^2``; the zero eigenvalues are the
    consensus modes and stay at 1. For an undirected graph (real ``lam``) the bound is exactly
    ``2 / lambda_max(L)``. Since ``lambda_max(L) <= 2 D_max``, ``ts < 1/D_max`` always suffices,
    but ``ts = 1/D_max`` does not (a single edge oscillates with ``ts = 1``).

    Parameters
    ----------
    A : (N, N) adjacency

    Returns
    -------
    ts_max : the bound, exclusive; ``inf`` for a graph without edges
    """
    lam = np.linalg.eigvals(laplacian(A))
    nonzero = lam[np.abs(lam) > 1e-9 * max(1.0, float(np.abs(lam).max()))]
    if nonzero.size == 0:
        return float("inf")
    return float(np.min(2.0 * nonzero.real / np.abs(nonzero) ** 2))
