"""NMPC solver interface: one problem statement, interchangeable backends.

A controller states its optimal control problem once, symbolically, as an `NlpProblem`

    minimise_w   1/2 ||r(w, p)||^2 + q(p)' w
    subject to   lbg(p) <= g(w, p) <= ubg(p)
                 lbw(p) <=   w     <= ubw(p)

(a nonlinear least-squares cost plus a linear term, which is what epigraph reformulations of
norm costs produce) and asks `make_solver(problem, backend)` for a solver. Backends:

- ``"rti"`` (default): one Gauss-Newton SQP real-time iteration per sample (the SQP-RTI scheme
  the thesis' later chapters ran with acados): linearise r and g at the warm start with CasADi,
  solve one dense convex QP with piqp (interior point) or DAQP (dual active set, the faster
  one for the ch. 6 problems: 0.22 ms against 0.75 ms for 67 variables and 160 rows). No
  compiler needed.
- ``"exact"``: the same NLP solved to convergence with IPOPT (bundled with CasADi), the
  reference for tests and studies (the thesis solved ch. 4 with MATLAB's converged NMPC).

Later backends (acados) implement the same `solve(w0, p) -> SolveResult` call.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Literal, NamedTuple, Protocol

import casadi as ca
import numpy as np

from mascot.controllers import qp as qp_solvers

__all__ = [
    "Backend",
    "ExactSolver",
    "NlpProblem",
    "HESSIAN_REGULARISATION",
    "NmpcSolver",
    "RtiSolver",
    "SolveResult",
    "make_solver",
]

Backend = Literal["rti", "exact"]

# Gauss-Newton Hessians of recovery-state costs can be singular along input directions that
# carry no weight (J_i,S has no J_u term); a tiny Levenberg term makes the QP strictly convex
# without changing the solution measurably (1e-8 against weights of order 1).
HESSIAN_REGULARISATION = 1e-8


@dataclass(frozen=True, eq=False)
class NlpProblem:
    """Symbolic statement of a parametric NLP (see module docstring); all fields are CasADi SX.

    `residuals`, `g`, `lbg`, `ubg` are column vectors; `linear_cost`, `lbw`, `ubw` have the
    length of `w`. Bounds may depend on `p` only.
    """

    w: ca.SX
    p: ca.SX
    residuals: ca.SX
    linear_cost: ca.SX
    g: ca.SX
    lbg: ca.SX
    ubg: ca.SX
    lbw: ca.SX
    ubw: ca.SX

    @property
    def n_w(self) -> int:
        return int(self.w.numel())

    @property
    def n_p(self) -> int:
        return int(self.p.numel())

    def cost(self) -> ca.SX:
        return 0.5 * ca.sumsqr(self.residuals) + ca.dot(self.linear_cost, self.w)


@dataclass(frozen=True)
class SolveResult:
    """Outcome of one solve: the new iterate and whether the backend reported success."""

    w: np.ndarray
    success: bool
    status: str


class NmpcSolver(Protocol):
    def solve(self, w0: np.ndarray, p: np.ndarray) -> SolveResult: ...


class _RtiData(NamedTuple):
    """`_rti_function`'s parts: the CasADi function of (w, p) and the constant part of the
    Gauss-Newton Hessian."""

    function: ca.Function
    hess_const: np.ndarray


@functools.lru_cache(maxsize=64)
def _rti_function(problem: NlpProblem) -> _RtiData:
    """The QP data of `RtiSolver` as one CasADi function of (w, p), built once per problem (a
    Monte Carlo study builds the same agent problem thousands of times; each solver gets its
    own evaluation buffer of it).

    Outputs: J_v, the residual rows whose Jacobian depends on (w, p) (dense (n_v, n_w)); the
    gradient; G' (dense (n_w, n_g): column-major, so the buffer is G in C order, as DAQP reads
    it); g(w, p); lbg, ubg, lbw, ubw. The Hessian J'J splits into J_c'J_c, from the rows
    whose Jacobian is constant (with a linear prediction model, every tracking residual),
    computed here once, and J_v'J_v, formed per call. The QP's bounds lbg - g + G w are
    formed per call too (one matrix-vector product): as SX they were a third of the
    instructions.
    """
    w, p, r = problem.w, problem.p, problem.residuals
    wp = ca.vertcat(w, p)
    jac_r = ca.jacobian(r, w)
    varying = [i for i in range(r.numel()) if ca.depends_on(jac_r[i, :], wp)]
    const = sorted(set(range(r.numel())) - set(varying))
    jac_c = np.array(ca.evalf(jac_r[const, :]), dtype=float).reshape(len(const), problem.n_w)
    hess_const = jac_c.T @ jac_c + HESSIAN_REGULARISATION * np.eye(problem.n_w)
    jac_v = jac_r[varying, :]
    # Rows with a constant Jacobian are affine in w: their part of J'(r - J w) is J_c' r_c(0, p).
    r_c0 = ca.substitute(r[const], w, ca.DM.zeros(problem.n_w))
    grad = (
        ca.mtimes(ca.DM(jac_c).T, r_c0)
        + ca.mtimes(jac_v.T, r[varying] - ca.mtimes(jac_v, w))
        + problem.linear_cost
    )
    outputs = [
        ca.densify(jac_v),
        ca.densify(grad),
        ca.densify(ca.jacobian(problem.g, w).T),
        ca.densify(problem.g),
        ca.densify(problem.lbg),
        ca.densify(problem.ubg),
        ca.densify(problem.lbw),
        ca.densify(problem.ubw),
    ]
    # Common subexpressions computed once (the same operations on the same values: the same
    # numbers, about 10 % fewer instructions for the ch. 4 and ch. 6 problems).
    return _RtiData(ca.Function("rti_qp", [w, p], ca.cse(outputs)), hess_const)


class RtiSolver:
    """Gauss-Newton SQP real-time iteration: one dense QP per call (`qp`: piqp or daqp).

    `levenberg_marquardt` (lambda >= 0) adds lambda/2 ||w - w0||^2 to the QP: a proximal term
    that damps the step from the warm start and vanishes where the iteration has converged
    (so the closed loop's fixed points are the NMPC's). One iteration per sample on a
    non-convex problem whose inputs carry little weight (ch. 5's followers in recovery, with
    no rate bound) can otherwise jump between the box corners every sample and stall.

    At the warm start w0 the QP is
        min 1/2 w'(J'J) w + (J'(r0 - J w0) + q)' w   s.t.  lbg - g0 + G w0 <= G w <= ubg - ...
    i.e. the Gauss-Newton model of the cost and the linearised constraints, written in w itself
    so the QP solution is the next iterate. The condensed problems here have tens of variables,
    for which dense QP solvers are faster than sparse ones.
    """

    def __init__(
        self,
        problem: NlpProblem,
        *,
        qp: qp_solvers.QpName = "piqp",
        levenberg_marquardt: float = 0.0,
    ) -> None:
        if levenberg_marquardt < 0:
            raise ValueError(f"levenberg_marquardt must be >= 0, got {levenberg_marquardt}")
        self._lm = float(levenberg_marquardt)
        function, self._hess_const = _rti_function(problem)
        # Evaluate into preallocated arrays (CasADi's buffer interface): converting the DM
        # outputs to NumPy cost more than the QP solve itself. Dense outputs are column-major.
        self._w0 = np.zeros(problem.n_w)
        self._p = np.zeros(problem.n_p)
        self._buffer, self._evaluate = function.buffer()
        self._buffer.set_arg(0, memoryview(self._w0))
        self._buffer.set_arg(1, memoryview(self._p))
        self._out = []
        for j in range(function.n_out()):
            flat = np.zeros(function.numel_out(j))
            self._buffer.set_res(j, memoryview(flat))
            self._out.append(flat)
        n_v = function.size1_out(0)
        self._jac_v = self._out[0].reshape((n_v, problem.n_w), order="F")
        self._jac_g = self._out[2].reshape((-1, problem.n_w))  # G' column-major: G in C order
        self._hess = np.zeros((problem.n_w, problem.n_w))
        self._qp = qp_solvers.make_qp(qp)

    def solve(self, w0: np.ndarray, p: np.ndarray) -> SolveResult:
        self._w0[:] = w0
        self._p[:] = p
        self._evaluate()
        _, grad, _, g, lbg, ubg, lbw, ubw = self._out
        hess = np.matmul(self._jac_v.T, self._jac_v, out=self._hess)
        hess += self._hess_const
        if self._lm:  # in place: the buffers are rewritten by the next evaluation
            hess.ravel()[:: len(hess) + 1] += self._lm
            grad -= self._lm * self._w0
        offset = self._jac_g @ self._w0 - g  # G w0 - g(w0): the linearised rows' offset
        x, status = self._qp.solve(hess, grad, self._jac_g, lbg + offset, ubg + offset, lbw, ubw)
        if x is None:
            return SolveResult(w=np.asarray(w0, dtype=float), success=False, status=status)
        return SolveResult(w=x, success=True, status=status)


class ExactSolver:
    """The same NLP solved to convergence by IPOPT, warm-started at w0."""

    def __init__(self, problem: NlpProblem, *, tol: float = 1e-8, max_iter: int = 200) -> None:
        nlp = {"x": problem.w, "p": problem.p, "f": problem.cost(), "g": problem.g}
        opts = {
            "print_time": False,
            # Parametric sensitivities are not needed, and sqrt(weight) terms make them NaN
            # at zero weights.
            "calc_lam_p": False,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "tol": tol,
                "max_iter": max_iter,
                "warm_start_init_point": "yes",
                "mu_init": 1e-3,
            },
        }
        self._nlp = ca.nlpsol("exact_nmpc", "ipopt", nlp, opts)
        self._bounds = ca.Function(
            "exact_bounds",
            [problem.p],
            [problem.lbg, problem.ubg, problem.lbw, problem.ubw],
        )

    def solve(self, w0: np.ndarray, p: np.ndarray) -> SolveResult:
        lbg, ubg, lbw, ubw = (np.asarray(x, dtype=float).ravel() for x in self._bounds(p))
        # Start strictly inside the simple bounds: IPOPT moves it there anyway.
        x0 = np.clip(w0, lbw, ubw)
        sol = self._nlp(x0=x0, p=p, lbg=lbg, ubg=ubg, lbx=lbw, ubx=ubw)
        stats = self._nlp.stats()
        ok = bool(stats["success"])
        w = np.asarray(sol["x"], dtype=float).ravel() if ok else np.asarray(w0, dtype=float)
        return SolveResult(w=w, success=ok, status=str(stats["return_status"]))


def make_solver(
    problem: NlpProblem,
    backend: Backend = "rti",
    *,
    qp: qp_solvers.QpName = "piqp",
    levenberg_marquardt: float = 0.0,
) -> NmpcSolver:
    """Build the solver of `backend` for `problem` (the scenario key ``nmpc.backend``); `qp`
    and `levenberg_marquardt` are the RTI's (IPOPT converges: it needs no damping)."""
    if backend == "rti":
        return RtiSolver(problem, qp=qp, levenberg_marquardt=levenberg_marquardt)
    if backend == "exact":
        return ExactSolver(problem)
    raise ValueError(f"unknown NMPC backend {backend!r}; allowed: 'rti', 'exact'")
