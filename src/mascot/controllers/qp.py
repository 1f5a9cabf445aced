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


class DaqpQp:
    def __init__(self) -> None:
        import daqp

        self._daqp = daqp
        self._sense: np.ndarray | None = None

    def solve(self, P, c, G, h_l, h_u, x_l, x_u):
        upper = np.minimum(np.concatenate([x_u, h_u]), _DAQP_INF)
        lower = np.maximum(np.concatenate([x_l, h_l]), -_DAQP_INF)
        if self._sense is None or len(self._sense) != len(upper):
            self._sense = np.zeros(len(upper), dtype=np.int32)
        x, _, flag, info = self._daqp.solve(
            np.ascontiguousarray(P), c, np.ascontiguousarray(G), upper, lower, self._sense
        )
        if flag <= 0:
            self._sense[:] = 0
            return None, f"daqp exit flag {flag}"
        # Start the next solve from this active set (DAQP's sense bits: 1 active, 2 lower).
        lam = np.asarray(info["lam"])
        self._sense = np.where(lam > 0.0, 1, np.where(lam < 0.0, 3, 0)).astype(np.int32)
        return np.asarray(x, dtype=float), f"daqp exit flag {flag}"


def make_qp(name: QpName) -> DenseQp:
    if name == "piqp":
        return PiqpQp()
    if name == "daqp":
        return DaqpQp()
    raise ValueError(f"unknown QP solver {name!r}; allowed: 'piqp', 'daqp'")
