"""Optimal control problems in stage form, and the condensed NLP the `rti`/`exact` backends solve.

A controller states its problem once, stage by stage, the way acados' `AcadosOcp` does:

    minimise    sum_{l=0}^{H-1} [ y(x_l, u_l, p_l)' W y(x_l, u_l, p_l) + c(x_l, u_l, p_l) ]
                + y_e(x_H, p_H)' W_e y_e(x_H, p_H)
                + sum_{l=1}^{H} sum_r ( z1_r s_rl + z2_r s_rl^2 )
    subject to  x_0 = x0,   x_{l+1} = F(x_l, u_l)                   l = 0..H-1
                lbu <= u_l <= ubu                                   l = 0..H-1
                lbg <= g(x_l, u_l, p_l) <= ubg                      l = 0..H-1
                lbx <= x_l[idxbx] <= ubx                            l = 1..H
                h(x_l, p_l) >= -s_l,   s_l >= 0                     l = 1..H
                u_l[held] = u_{n_c-1}[held]                         l = n_c..H-1

with W, W_e diagonal (the nonlinear least-squares cost of Eqs. (4.13), (6.9); W may differ from
stage to stage, W_l, where a sum of the thesis' cost does not reach every stage), an optional
linear stage cost c (epigraph variables of a norm cost, as J_p (4.11)), hard input boxes, hard
stage constraints g (rate bounds as (4.7), epigraph rows), hard state boxes, soft state
constraints h >= 0 with an L1 + L2 slack penalty (as Eq. (6.12)), and move blocking: after the
control horizon n_c the `held` inputs keep their last value (MATLAB's ControlHorizon, the
thesis' N_c of Sec. 4.2). p_l is the stage parameter, one value per stage l = 0..H (references,
neighbours' assumed positions, the weights of the stage).

`condense` derives from it the single-shooting `NlpProblem` of `mascot.controllers.nmpc`
(variables: the inputs each stage owns, and the slacks), so `rti` and `exact` solve exactly this
statement and the acados backend reads the same fields. Two deliberate differences in the
condensed form:

- each soft row r has **one slack over the whole horizon** (s_r >= -h_r(x_l) for every l)
  instead of one per stage. It is still an exact penalty: whenever the hard-constrained problem
  is feasible and z1_r exceeds the sum of row r's multipliers over the stages (per stage,
  acados' form needs each multiplier below z1_r), both give the hard solution with zero slack.
  It keeps the dense QP at n_u H + n_h variables (a per-stage slack would quadruple the QP for
  7 neighbours; measured 4 ms instead of 0.4 ms per piqp solve);
- a held input after the control horizon is not a variable at all, and a g row that blocking
  makes identically zero (the rate of a held input) is dropped: the QP has the size of the
  problem's real freedom.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import NamedTuple

import casadi as ca
import numpy as np

from mascot.controllers.nmpc import Backend, NlpProblem, make_solver
from mascot.controllers.qp import QpName

__all__ = ["Condensed", "OcpSolution", "OcpSolver", "StageOcp", "condense"]


@dataclass(frozen=True, eq=False)
class StageOcp:
    """The stage-form problem of the module docstring. Symbols and expressions are CasADi SX:
    `x_next` of (x, u); `y`, `g`, `c` of (x, u, p); `y_e` and `h` of (x, p). Weights and bounds
    are NumPy arrays (bounds may be +-inf); `w` is (n_y,), or (H, n_y) for stage-varying
    weights. `control_horizon` None: no blocking; `held` empty with a control horizon: every
    input is held."""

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
    g: ca.SX = field(default_factory=lambda: ca.SX(0, 1))
    lbg: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ubg: np.ndarray = field(default_factory=lambda: np.zeros(0))
    c: ca.SX | None = None
    control_horizon: int | None = None
    held: tuple[int, ...] = ()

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

    @property
    def n_g(self) -> int:
        return int(self.g.numel())

    @property
    def n_c(self) -> int:
        """The control horizon (the horizon itself without blocking)."""
        return self.horizon if self.control_horizon is None else self.control_horizon

    @property
    def held_inputs(self) -> tuple[int, ...]:
        """Inputs held after the control horizon (none without blocking)."""
        if self.control_horizon is None:
            return ()
        return self.held or tuple(range(self.n_u))

    @property
    def stage_weights(self) -> np.ndarray:
        """(H, n_y) the weight of every residual at every stage."""
        w = np.asarray(self.w, dtype=float)
        return np.broadcast_to(w, (self.horizon, int(self.y.numel())))

    def __post_init__(self) -> None:
        n_y = int(self.y.numel())
        if np.shape(self.w) not in ((n_y,), (self.horizon, n_y)):
            raise ValueError(
                f"StageOcp.w has shape {np.shape(self.w)}, expected ({n_y},) or "
                f"({self.horizon}, {n_y})"
            )
        shapes = {
            "w_e": (self.w_e, int(self.y_e.numel())),
            "z1": (self.z1, self.n_h),
            "z2": (self.z2, self.n_h),
            "lbu": (self.lbu, self.n_u),
            "ubu": (self.ubu, self.n_u),
            "lbx": (self.lbx, len(self.idxbx)),
            "ubx": (self.ubx, len(self.idxbx)),
            "lbg": (self.lbg, self.n_g),
            "ubg": (self.ubg, self.n_g),
        }
        for name, (value, n) in shapes.items():
            if np.shape(value) != (n,):
                raise ValueError(f"StageOcp.{name} has shape {np.shape(value)}, expected ({n},)")
        if np.any(np.asarray(self.w) < 0) or np.any(np.asarray(self.w_e) < 0):
            raise ValueError("StageOcp weights must be >= 0")
        if self.horizon < 1:
            raise ValueError("StageOcp.horizon must be >= 1")
        if not 1 <= self.n_c <= self.horizon:
            raise ValueError(f"StageOcp.control_horizon must be in 1..{self.horizon}")
        if any(not 0 <= i < self.n_u for i in self.held):
            raise ValueError(f"StageOcp.held names inputs outside 0..{self.n_u - 1}")


class Condensed(NamedTuple):
    """`condense`'s output: the NLP, the function (w, P) -> states (n_x, H+1), and where each
    stage's inputs sit in w: `inputs[l, i]` is the index of u_l[i] (held inputs after the
    control horizon share the index of their value at stage n_c - 1)."""

    problem: NlpProblem
    trajectory: ca.Function
    inputs: np.ndarray


def _stage_inputs(ocp: StageOcp) -> tuple[list[ca.SX], list[ca.SX], np.ndarray]:
    """The symbols each stage owns (w's pieces, in order), every stage's input vector (held
    inputs after the control horizon taken from stage n_c - 1), and their indices in w."""
    held, n_u = set(ocp.held_inputs), ocp.n_u
    free = [i for i in range(n_u) if i not in held]
    pieces: list[ca.SX] = []
    inputs: list[ca.SX] = []
    index = np.empty((ocp.horizon, n_u), dtype=int)
    offset = 0
    for k in range(ocp.horizon):
        if k < ocp.n_c:
            uk = ca.SX.sym(f"u{k}", n_u)
            pieces.append(uk)
            index[k] = offset + np.arange(n_u)
            offset += n_u
        else:
            own = ca.SX.sym(f"u{k}", len(free))
            if free:
                pieces.append(own)
            parts = []
            for i in range(n_u):
                if i in held:
                    parts.append(inputs[ocp.n_c - 1][i])
                    index[k, i] = index[ocp.n_c - 1, i]
                else:
                    parts.append(own[free.index(i)])
                    index[k, i] = offset + free.index(i)
            offset += len(free)
            uk = ca.vertcat(*parts)
        inputs.append(uk)
    return pieces, inputs, index


@functools.lru_cache(maxsize=64)
def condense(ocp: StageOcp) -> Condensed:
    """The single-shooting NLP of `ocp` (built once per problem).

    NLP variables w = [the inputs each stage owns; s] (s: one slack per soft row); NLP
    parameter P = [x0; p_0; ..; p_H]. The cost is written as 1/2 ||r||^2 + q'w, so each
    weighted residual is scaled by sqrt(2 W).
    """
    f = ca.Function("F", [ocp.x, ocp.u], [ocp.x_next])
    y = ca.Function("y", [ocp.x, ocp.u, ocp.p], [ocp.y])
    y_e = ca.Function("y_e", [ocp.x, ocp.p], [ocp.y_e])
    h = ca.Function("h", [ocp.x, ocp.p], [ocp.h])
    g = ca.Function("g", [ocp.x, ocp.u, ocp.p], [ocp.g])
    big_h = ocp.horizon
    x0 = ca.SX.sym("x0", ocp.n_x)
    stage_p = [ca.SX.sym(f"p{k}", ocp.n_p) for k in range(big_h + 1)]
    pieces, u, index = _stage_inputs(ocp)
    s = ca.SX.sym("s", ocp.n_h)
    sw = np.sqrt(2.0 * ocp.stage_weights)
    sw_e = np.sqrt(2.0 * np.asarray(ocp.w_e, dtype=float))
    lbg_g, ubg_g = np.asarray(ocp.lbg, dtype=float), np.asarray(ocp.ubg, dtype=float)
    states, residuals, rows, lbg, ubg, linear = [x0], [], [], [], [], []
    x = x0
    for k in range(big_h):
        residuals.append(sw[k] * y(x, u[k], stage_p[k]))
        if ocp.n_g:
            gk = g(x, u[k], stage_p[k])
            keep = [r for r in range(ocp.n_g) if not gk[r].is_zero()]
            dropped = sorted(set(range(ocp.n_g)) - set(keep))
            if np.any(lbg_g[dropped] > 0) or np.any(ubg_g[dropped] < 0):
                raise ValueError(f"StageOcp.g: rows {dropped} are 0 at stage {k}, out of bounds")
            if keep:
                rows.append(gk[keep])
                lbg.append(lbg_g[keep])
                ubg.append(ubg_g[keep])
        if ocp.c is not None:
            linear.append(ca.substitute(ocp.c, ca.vertcat(ocp.x, ocp.u, ocp.p),
                                        ca.vertcat(x, u[k], stage_p[k])))  # fmt: skip
        x = f(x, u[k])
        states.append(x)
        rows.append(h(x, stage_p[k + 1]) + s)
        lbg.append(np.zeros(ocp.n_h))
        ubg.append(np.full(ocp.n_h, np.inf))
        if ocp.idxbx:
            rows.append(ca.vertcat(*[x[i] for i in ocp.idxbx]))
            lbg.append(np.asarray(ocp.lbx, dtype=float))
            ubg.append(np.asarray(ocp.ubx, dtype=float))
    residuals.append(sw_e * y_e(x, stage_p[big_h]))
    residuals.append(np.sqrt(2.0 * np.asarray(ocp.z2, dtype=float)) * s)
    w = ca.vertcat(*pieces, s)
    p = ca.vertcat(x0, *stage_p)
    n_in = int(w.numel()) - ocp.n_h
    z1 = ca.DM(np.asarray(ocp.z1, dtype=float))
    if linear:
        q = ca.jacobian(ca.sum1(ca.vertcat(*linear)), w).T
        if ca.depends_on(q, w):
            raise ValueError("StageOcp.c must be linear in the inputs and states")
        linear_cost = q + ca.vertcat(ca.DM.zeros(n_in), z1)
    else:
        linear_cost = ca.vertcat(ca.DM.zeros(n_in), z1)
    lbu = np.asarray(ocp.lbu, dtype=float)[_owners(index, n_in)]
    ubu = np.asarray(ocp.ubu, dtype=float)[_owners(index, n_in)]
    problem = NlpProblem(
        w=w,
        p=p,
        residuals=ca.vertcat(*residuals),
        linear_cost=linear_cost,
        g=ca.vertcat(*rows),
        lbg=ca.DM(np.concatenate(lbg)),
        ubg=ca.DM(np.concatenate(ubg)),
        lbw=ca.DM(np.concatenate([lbu, np.zeros(ocp.n_h)])),
        ubw=ca.DM(np.concatenate([ubu, np.full(ocp.n_h, np.inf)])),
    )
    return Condensed(problem, ca.Function("trajectory", [w, p], [ca.horzcat(*states)]), index)


def _owners(index: np.ndarray, n_in: int) -> np.ndarray:
    """(n_in,) the input component (0..n_u-1) each input variable of w is."""
    owner = np.empty(n_in, dtype=int)
    for k in range(index.shape[0]):
        owner[index[k]] = np.arange(index.shape[1])
    return owner


@dataclass(frozen=True)
class OcpSolution:
    """One solve: inputs u_0..u_{H-1} (H, n_u), states x_0..x_H (H+1, n_x) (None from a
    solver built without them), the slack of each soft row (n_h,), and whether the backend
    succeeded (if not, this is the previous solution shifted one stage)."""

    inputs: np.ndarray
    states: np.ndarray | None
    slacks: np.ndarray
    success: bool
    status: str


class OcpSolver:
    """A `StageOcp` solved by one backend ("rti" or "exact", through `condense`), warm-started
    each call by the previous solution shifted one stage (the last input held). `states`:
    also evaluate the predicted states of each solution (an agent that rolls its plan out
    itself saves the evaluation); `levenberg_marquardt`: the rti backend's proximal damping
    (`nmpc.RtiSolver`)."""

    def __init__(
        self,
        ocp: StageOcp,
        backend: Backend = "rti",
        *,
        qp: QpName = "daqp",
        states: bool = True,
        levenberg_marquardt: float = 0.0,
    ) -> None:
        self.ocp = ocp
        self.states = states
        problem, trajectory, self._index = condense(ocp)
        self._solver = make_solver(problem, backend, qp=qp, levenberg_marquardt=levenberg_marquardt)
        self._n_in = problem.n_w - ocp.n_h
        # A stage's inputs after the shift are the next stage's (the last stage's stay).
        self._shift = self._index[np.minimum(np.arange(ocp.horizon) + 1, ocp.horizon - 1)]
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
        w[self._index] = self._w[self._shift]
        return w

    def solve(self, x0: np.ndarray, stage_params: np.ndarray) -> OcpSolution:
        """Solve from state x0 (n_x,) with stage parameters (H+1, n_p)."""
        n_x = self.ocp.n_x
        self._P[:n_x] = x0
        self._P[n_x:] = np.ravel(stage_params)
        w0 = self._shifted()
        result = self._solver.solve(w0, self._P)
        self._w = result.w
        states = None
        if self.states:
            self._w_in[:] = result.w
            self._evaluate()
            states = self._x.reshape(self.ocp.horizon + 1, n_x).copy()
        return OcpSolution(
            inputs=self._w[self._index],
            states=states,
            slacks=self._w[self._n_in :].copy(),
            success=result.success,
            status=result.status,
        )
