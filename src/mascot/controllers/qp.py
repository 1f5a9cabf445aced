"""Dense convex QP solvers behind one call, for the RTI backend (`mascot.controllers.nmpc`):

    minimise 1/2 w' P w + c' w   subject to   h_l <= G w <= h_u,   x_l <= w <= x_u

- ``"piqp"``: proximal interior point (piqp's dense solver). Infinite bounds are passed as they
  are (piqp drops them; a large finite stand-in made it report infeasibility).
- ``"daqp"``: dual active set (DAQP), warm-started with the previous active set. For the small
  condensed MPC QPs here it is about four times faster than piqp, with the same solution to
  1e-9 (chapter-6 follower, 67 variables, 160 rows: 0.22 ms against 0.75 ms).

Both need P positive definite on the free directions (the RTI adds a tiny Levenberg term).
"""

from __future__ import annotations

from typing import Literal, Protocol

import numba
import numpy as np
import piqp

__all__ = ["DaqpQp", "DenseQp", "PiqpQp", "QpName", "make_qp"]

QpName = Literal["piqp", "daqp"]


class DenseQp(Protocol):
    def solve(self, P, c, G, h_l, h_u, x_l, x_u) -> tuple[np.ndarray | None, str]:
        """The minimiser (None if the solver did not succeed) and the solver's status."""
        ...


class PiqpQp:
    def __init__(self) -> None:
        self._qp = piqp.DenseSolver()
        self._qp.settings.verbose = False
        self._qp.settings.compute_timings = False
        self._ready = False

    def solve(self, P, c, G, h_l, h_u, x_l, x_u):
        args = {"P": P, "c": c, "G": G, "h_l": h_l, "h_u": h_u, "x_l": x_l, "x_u": x_u}
        if self._ready:
            self._qp.update(**args)
        else:
            self._qp.setup(A=None, b=None, **args)
            self._ready = True
        status = self._qp.solve()
        if status != piqp.PIQP_SOLVED:
            return None, str(status)
        return np.array(self._qp.result.x, dtype=float), str(status)


# DAQP reads bounds at or beyond this magnitude as infinite.
_DAQP_INF = 1e30
# A row is dropped only if the variable box keeps it at least this far (relative to its bound)
# from binding: room for round-off in the interval sums and for DAQP's primal tolerance (1e-6)
# on the box itself.
_IMPLIED_MARGIN = 1e-6


@numba.njit(cache=True)
def implied_by_box(G, h_l, h_u, x_l, x_u) -> np.ndarray:
    """(m,) bool: the rows of h_l <= G w <= h_u that every w of the box x_l <= w <= x_u meets,
    by interval arithmetic (the extremes of G_i w over a box are at its corners, column by
    column; bounds at or beyond `_DAQP_INF` are infinite). Dropping them leaves the feasible
    set, hence the minimiser of a strictly convex QP, unchanged."""
    m, n = G.shape
    implied = np.empty(m, dtype=np.bool_)
    for i in range(m):
        lo, hi = 0.0, 0.0  # the smallest and largest G_i w over the box
        for j in range(n):
            g = G[i, j]
            if g > 0.0:
                lo += -np.inf if x_l[j] <= -_DAQP_INF else g * x_l[j]
                hi += np.inf if x_u[j] >= _DAQP_INF else g * x_u[j]
            elif g < 0.0:
                lo += -np.inf if x_u[j] >= _DAQP_INF else g * x_u[j]
                hi += np.inf if x_l[j] <= -_DAQP_INF else g * x_l[j]
        lower_met = h_l[i] <= -_DAQP_INF or lo >= h_l[i] + _IMPLIED_MARGIN * (1.0 + abs(h_l[i]))
        upper_met = h_u[i] >= _DAQP_INF or hi <= h_u[i] - _IMPLIED_MARGIN * (1.0 + abs(h_u[i]))
        implied[i] = lower_met and upper_met
    return implied


@numba.njit(cache=True)
def _reduced_problem(G, h_l, h_u, x_l, x_u, sense):
    """The rows DAQP gets, in one pass (each NumPy call here costs microseconds): G_kept
    (F-order, for the in-place triangular solve), the bounds of [box; G_kept] clipped to
    DAQP's infinity, the warm-start sense of each, and their indices in [box; G]."""
    m, n = G.shape
    keep = np.flatnonzero(~implied_by_box(G, h_l, h_u, x_l, x_u))
    rows = n + len(keep)
    G_kept = np.empty((n, len(keep))).T
    upper, lower = np.empty(rows), np.empty(rows)
    kept = np.empty(rows, dtype=np.int64)
    for i in range(n):
        upper[i], lower[i], kept[i] = min(x_u[i], _DAQP_INF), max(x_l[i], -_DAQP_INF), i
    for k in range(len(keep)):
        r = keep[k]
        G_kept[k, :] = G[r, :]
        upper[n + k], lower[n + k] = min(h_u[r], _DAQP_INF), max(h_l[r], -_DAQP_INF)
        kept[n + k] = n + r
    return G_kept, upper, lower, sense[kept], kept


@numba.njit(cache=True)
def _warm_start(sense, kept, lam):
    """Start the next solve from this active set (DAQP's sense bits: 1 active, 2 lower); a
    dropped row is inactive."""
    sense[:] = 0
    for k in range(len(kept)):
        sense[kept[k]] = 1 if lam[k] > 0.0 else (3 if lam[k] < 0.0 else 0)


class DaqpQp:
    """DAQP on the QP in the variables z = L'w (P = L L'), where the cost is 1/2 |z|^2.

    DAQP's own setup factors P and forms G L^-T with plain C loops; for a dense P that was
    most of its time (ch. 6 agent, 69 variables, 249 rows, DAQP's own timers: median setup
    0.3 ms, iterations 7 us). With the identity Hessian it only copies and scales the rows,
    and the factorisation and the triangular solve run in LAPACK/BLAS. The box on w becomes n
    general rows (L^-T), and general rows the box implies (`implied_by_box`: most collision
    rows of a ch. 6 agent, whose neighbours are out of reach at the early stages) are left
    out. A P that LAPACK cannot factor, or a solve that fails in z, goes to DAQP as it is.
    """

    def __init__(self) -> None:
        import daqp
        from scipy.linalg import blas, lapack

        self._daqp = daqp
        self._potrf, self._trsm, self._trsv = lapack.dpotrf, blas.dtrsm, blas.dtrsv
        self._sense = np.zeros(0, dtype=np.int32)
        self._eye = np.zeros((0, 0))
        self._P = np.zeros((0, 0))  # the P that `_factor` and `_box` belong to

    def solve(self, P, c, G, h_l, h_u, x_l, x_u):
        n = len(c)
        if len(self._sense) != n + len(h_l):
            self._sense = np.zeros(n + len(h_l), dtype=np.int32)
            self._eye = np.eye(n)
        # Where P does not change from solve to solve (no residual with a varying Jacobian:
        # ch. 6 experiments B and C), its factor and the box rows L^-T are kept.
        if self._P.shape != P.shape or not np.array_equal(P, self._P):
            factor, info = self._potrf(P, lower=1, clean=0)
            if info != 0:
                self._P = np.zeros((0, 0))
                return self._solve_as_is(P, c, G, h_l, h_u, x_l, x_u)
            self._factor, self._P = factor, np.array(P)
            self._box = self._trsm(1.0, factor, self._eye, side=1, lower=1, trans_a=1)
        factor = self._factor
        G_kept, upper, lower, sense, kept = _reduced_problem(G, h_l, h_u, x_l, x_u, self._sense)
        if len(G_kept):
            G_kept = self._trsm(1.0, factor, G_kept, side=1, lower=1, trans_a=1, overwrite_b=1)
        z, _, flag, info = self._daqp.solve(
            self._eye,
            self._trsv(factor, c, lower=1),  # L^-1 c
            np.vstack((self._box, G_kept)),  # [I; G_kept] L^-T, in C order
            upper,
            lower,
            sense,
        )
        if flag <= 0:
            # Seen with nmpc.collision_l2 = 1e-308 (a slack left with only the 1e-8
            # regularisation, so L is badly scaled): DAQP on the QP as it is solves it.
            return self._solve_as_is(P, c, G, h_l, h_u, x_l, x_u)
        _warm_start(self._sense, kept, info["lam"])
        return self._trsv(factor, z, lower=1, trans=1), f"daqp exit flag {flag}"  # w = L^-T z

    def _solve_as_is(self, P, c, G, h_l, h_u, x_l, x_u):
        upper = np.minimum(np.concatenate([x_u, h_u]), _DAQP_INF)
        lower = np.maximum(np.concatenate([x_l, h_l]), -_DAQP_INF)
        x, _, flag, info = self._daqp.solve(
            np.ascontiguousarray(P), c, np.ascontiguousarray(G), upper, lower, self._sense
        )
        if flag <= 0:
            self._sense[:] = 0
            return None, f"daqp exit flag {flag}"
        _warm_start(self._sense, np.arange(len(self._sense)), info["lam"])
        return np.asarray(x, dtype=float), f"daqp exit flag {flag}"


def make_qp(name: QpName) -> DenseQp:
    if name == "piqp":
        return PiqpQp()
    if name == "daqp":
        return DaqpQp()
    raise ValueError(f"unknown QP solver {name!r}; allowed: 'piqp', 'daqp'")
