"""Optimal control problems in stage form, and the condensed NLP the `rti`/`exact` backends solve.

A controller states its problem once, stage by stage, the way acados' `AcadosOcp` does:

    minimise    sum_{l=0}^{H-1} y(x_l, u_l, p_l)' W y(x_l, u_l, p_l)
                + y_e(x_H, p_H)' W_e y_e(x_H, p_H)
                + sum_{l=1}^{H} sum_r ( z1_r s_rl + z2_r s_rl^2 )
    subject to  x_0 = x0,   x_{l+1} = F(x_l, u_l)                   l = 0..H-1
                lbu <= u_l <= ubu                                   l = 0..H-1
                lbx <= x_l[idxbx] <= ubx                            l = 1..H
                h(x_l, p_l) >= -s_l,   s_l >= 0                     l = 1..H

with W, W_e diagonal (the nonlinear least-squares cost of Eq. (6.9)), hard input and state
boxes, and soft state constraints h >= 0 with an L1 + L2 slack penalty (as Eq. (6.12)). p_l is
the stage parameter, one value per stage l = 0..H (references, neighbours' assumed positions).

`condense` derives from it the single-shooting `NlpProblem` of `mascot.controllers.nmpc`
(variables: the inputs, and the slacks), so `rti` and `exact` solve exactly this statement and
an acados backend can read the same fields. One deliberate difference in the condensed form: each
soft row r has **one slack over the whole horizon** (s_r >= -h_r(x_l) for every l) instead of one
per stage. It is still an exact penalty: whenever the hard-constrained problem is feasible and z1_r
exceeds the sum of row r's multipliers over the stages (per stage, acados' form needs each
multiplier below z1_r), both give the hard solution with zero slack. It keeps the dense QP at n_u H
+ n_h variables (a per-stage slack would quadruple the QP for 7 neighbours; measured 4 ms instead of
0.4 ms per piqp solve).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mascot.controllers.nmpc import Backend, NlpProblem, make_solver
from mascot.controllers.qp import QpName

__all__ = ["OcpSolution", "OcpSolver", "StageOcp", "condense"]


@dataclass(frozen=True, eq=False)
class StageOcp:
    """The stage-form problem of the module docstring. Symbols and expressions are CasADi SX:
    `x_next` of (x, u); `y` of (x, u, p); `y_e` and `h` of (x, p). Weights and bounds are
    NumPy arrays (bounds may be +-inf)."""

    x: ca.SX
    u: ca.SX
    p: ca.SX
    x_next: ca.SX
    y: ca.SX
    w: np.ndarray
    y_e: ca.SX
    w_e: np.ndarray
    h: ca.SX
    z1: np.ndarray
    z2: np.ndarray
    lbu: np.ndarray
    ubu: np.ndarray
    idxbx: tuple[int, ...]
    lbx: np.ndarray
    ubx: np.ndarray
    horizon: int

    @property
    def n_x(self) -> int:
        return int(self.x.numel())

    @property
    def n_u(self) -> int:
        return int(self.u.numel())

    @property
    def n_p(self) -> int:
        return int(self.p.numel())

    @property
    def n_h(self) -> int:
        return int(self.h.numel())

    def __post_init__(self) -> None:
        shapes = {
            "w": (self.w, int(self.y.numel())),
            "w_e": (self.w_e, int(self.y_e.numel())),
            "z1": (self.z1, self.n_h),
            "z2": (self.z2, self.n_h),
            "lbu": (self.lbu, self.n_u),
            "ubu": (self.ubu, self.n_u),
            "lbx": (self.lbx, len(self.idxbx)),
            "ubx": (self.ubx, len(self.idxbx)),
        }
        for name, (value, n) in shapes.items():
            if np.shape(value) != (n,):
                raise ValueError(f"StageOcp.{name} has shape {np.shape(value)}, expected ({n},)")
        if np.any(np.asarray(self.w) < 0) or np.any(np.asarray(self.w_e) < 0):
            raise ValueError("StageOcp weights must be >= 0")
        if self.horizon < 1:
            raise ValueError("StageOcp.horizon must be >= 1")


def _functions(ocp: StageOcp):
    f = ca.Function("F", [ocp.x, ocp.u], [ocp.x_next])
    y = ca.Function("y", [ocp.x, ocp.u, ocp.p], [ocp.y])
    y_e = ca.Function("y_e", [ocp.x, ocp.p], [ocp.y_e])
    h = ca.Function("h", [ocp.x, ocp.p], [ocp.h])
    return f, y, y_e, h


@functools.lru_cache(maxsize=64)
def condense(ocp: StageOcp) -> tuple[NlpProblem, ca.Function]:
    """The single-shooting NLP of `ocp` and the function (w, P) -> states (n_x, H+1), built
    once per problem.

    NLP variables w = [u_0; ..; u_{H-1}; s] (s: one slack per soft row); NLP parameter
    P = [x0; p_0; ..; p_H]. The cost is written as 1/2 ||r||^2 + q'w, so each weighted
    residual is scaled by sqrt(2 W).
    """
    f, y, y_e, h = _functions(ocp)
    big_h, n_u = ocp.horizon, ocp.n_u
    x0 = ca.SX.sym("x0", ocp.n_x)
    stage_p = [ca.SX.sym(f"p{k}", ocp.n_p) for k in range(big_h + 1)]
    u = [ca.SX.sym(f"u{k}", n_u) for k in range(big_h)]
    s = ca.SX.sym("s", ocp.n_h)
    sw = np.sqrt(2.0 * np.asarray(ocp.w, dtype=float))
    sw_e = np.sqrt(2.0 * np.asarray(ocp.w_e, dtype=float))
    states, residuals, g, lbg, ubg = [x0], [], [], [], []
    x = x0
    for k in range(big_h):
        residuals.append(sw * y(x, u[k], stage_p[k]))
        x = f(x, u[k])
        states.append(x)
        g.append(h(x, stage_p[k + 1]) + s)
        lbg.append(np.zeros(ocp.n_h))
        ubg.append(np.full(ocp.n_h, np.inf))
        if ocp.idxbx:
            g.append(ca.vertcat(*[x[i] for i in ocp.idxbx]))
            lbg.append(np.asarray(ocp.lbx, dtype=float))
            ubg.append(np.asarray(ocp.ubx, dtype=float))
    residuals.append(sw_e * y_e(x, stage_p[big_h]))
    residuals.append(np.sqrt(2.0 * np.asarray(ocp.z2, dtype=float)) * s)
    w = ca.vertcat(*u, s)
    p = ca.vertcat(x0, *stage_p)
    n_uh = n_u * big_h
    problem = NlpProblem(
        w=w,
        p=p,
        residuals=ca.vertcat(*residuals),
        linear_cost=ca.vertcat(ca.DM.zeros(n_uh), ca.DM(np.asarray(ocp.z1, dtype=float))),
        g=ca.vertcat(*g),
        lbg=ca.DM(np.concatenate(lbg)),
        ubg=ca.DM(np.concatenate(ubg)),
        lbw=ca.DM(np.concatenate([np.tile(ocp.lbu, big_h), np.zeros(ocp.n_h)])),
        ubw=ca.DM(np.concatenate([np.tile(ocp.ubu, big_h), np.full(ocp.n_h, np.inf)])),
    )
    return problem, ca.Function("trajectory", [w, p], [ca.horzcat(*states)])


@dataclass(frozen=True)
class OcpSolution:
    """One solve: inputs u_0..u_{H-1} (H, n_u), states x_0..x_H (H+1, n_x), the slack of
    each soft row (n_h,), and whether the backend succeeded (if not, this is the previous
    solution shifted one stage, the fallback)."""

    inputs: np.ndarray
    states: np.ndarray
    slacks: np.ndarray
    success: bool
    status: str


class OcpSolver:
    """A `StageOcp` solved by one backend ("rti" or "exact", through `condense`), warm-started
    each call by the previous solution shifted one stage (the last input held)."""

    def __init__(self, ocp: StageOcp, backend: Backend = "rti", *, qp: QpName = "daqp") -> None:
        self.ocp = ocp
        problem, trajectory = condense(ocp)
        self._solver = make_solver(problem, backend, qp=qp)
        self._n_uh = ocp.n_u * ocp.horizon
        self._P = np.zeros(problem.n_p)
        self._w_in = np.zeros(problem.n_w)
        self._buffer, self._evaluate = trajectory.buffer()
        self._buffer.set_arg(0, memoryview(self._w_in))
        self._buffer.set_arg(1, memoryview(self._P))
        self._x = np.zeros(ocp.n_x * (ocp.horizon + 1))
        self._buffer.set_res(0, memoryview(self._x))
        self.reset()

    def reset(self) -> None:
        """Forget the warm start (inputs zero)."""
        self._w = np.zeros_like(self._w_in)

    def _shifted(self) -> np.ndarray:
        w = self._w.copy()
        n_u = self.ocp.n_u
        w[: self._n_uh - n_u] = self._w[n_u : self._n_uh]
        return w

    def solve(self, x0: np.ndarray, stage_params: np.ndarray) -> OcpSolution:
        """Solve from state x0 (n_x,) with stage parameters (H+1, n_p)."""
        n_x = self.ocp.n_x
        self._P[:n_x] = x0
        self._P[n_x:] = np.ravel(stage_params)
        w0 = self._shifted()
        result = self._solver.solve(w0, self._P)
        self._w = result.w
        self._w_in[:] = result.w
        self._evaluate()
        return OcpSolution(
            inputs=self._w[: self._n_uh].reshape(self.ocp.horizon, self.ocp.n_u),
            states=self._x.reshape(self.ocp.horizon + 1, n_x).copy(),
            slacks=self._w[self._n_uh :].copy(),
            success=result.success,
            status=result.status,
        )
