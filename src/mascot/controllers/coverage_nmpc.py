"""Per-agent coverage NMPC of the leader-follower swarm, thesis Sec. 4.2-4.4.

Each agent i solves, every sample, Eqs. (4.2)-(4.7) for the single integrator (4.1) with the
cost of its role and of the swarm state (Sec. 4.3):

- leader, tracking  J_1,T = w_p J_p + w_z J_z + w_u J_u + w_du J_du        (4.9)
- follower, tracking J_i,T = w_l J_l + w_z J_z + w_u J_u + w_du J_du       (4.10)
- leader, recovery  J_1,S = w_z J_z + w_u J_u + w_du J_du                  (4.16)
- follower, recovery J_i,S = w_l J_l + w_z J_z + w_f J_f                   (4.17)

The weights are parameters of one problem per role, so switching state never rebuilds a solver
and the RTI warm start carries over.

Reformulations (the thesis' costs are non-smooth):

- J_p (4.11), a sum of infinity norms, is written exactly with epigraph variables t_k >= |e_x|,
  t_k >= |e_y| and the linear cost w_p sum_k t_k.
- J_l (4.15) and J_f (4.18) square (||.||_inf - c), which is not convex in the norm, so an
  epigraph would change the cost (it could not penalise being too close). They use a smooth
  infinity norm instead: |a| ~ sqrt(a^2 + eps^2) and max(a, b) ~ (a + b + sqrt((a-b)^2 + eps^2))/2,
  which over-estimates ||.||_inf by at most 1.5 eps (eps = ``nmpc.smooth_eps_m``).
- The 2-norms of J_z, J_u, J_du (4.12)-(4.14) are read as squared norms, the standard quadratic
  MPC cost (MATLAB's nlmpc, which the thesis used, weights squared errors); J_z of a scalar
  would otherwise be an absolute value.
- The collision constraint (4.5) is kept for followers against every other agent's broadcast
  prediction, softened by one slack per neighbour with an exact (linear) penalty so a QP is
  never infeasible; `min_distance_m` in the metrics reports what was achieved.

Inputs after the control horizon are held: u(t+k) = u(t+Nc-1) for k >= Nc. The reference
altitude is the one mapped from the bandwidth measured at the agent's current position
(a measurable disturbance, Sec. 4.5), held over the horizon.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mascot.controllers.nmpc import Backend, NlpProblem, NmpcSolver, make_solver
from mascot.errors import SolverFallbackWarning
from mascot.models.dynamics import SingleIntegrator

__all__ = [
    "AgentLimits",
    "CoverageNmpc",
    "LEADER_WEIGHT_NAMES",
    "FOLLOWER_WEIGHT_NAMES",
    "smooth_inf_norm",
]

LEADER_WEIGHT_NAMES = ("w_p", "w_z", "w_u", "w_du")
FOLLOWER_WEIGHT_NAMES = ("w_l", "w_z", "w_u", "w_du", "w_f")


@dataclass(frozen=True)
class AgentLimits:
    """Constraints (4.4), (4.6), (4.7) of one agent, SI units."""

    uxy_max: float  # m/s, |u_x|, |u_y| bound
    uz_max: float  # m/s, |u_z| bound
    du_max: float  # m/s per sample, |Delta u| bound (each axis); inf: none (ch. 5, Sec. 5.2)
    z_min: float  # m
    z_max: float  # m


def smooth_inf_norm(dx, dy, eps: float):
    """Smooth over-estimate of max(|dx|, |dy|), error in [0, 1.5 eps] (see module docstring)."""
    ax = ca.sqrt(dx * dx + eps * eps)
    ay = ca.sqrt(dy * dy + eps * eps)
    return 0.5 * (ax + ay + ca.sqrt((ax - ay) ** 2 + eps * eps))


def _predict(model: SingleIntegrator, s0, inputs, *, n_p: int):
    """States s(t+1..t+Np) of the model (4.1) with inputs held after the control horizon,
    (3, Np): the CasADi twin of the step the plant integrates."""
    n_c = len(inputs)
    states, s = [], s0
    for k in range(n_p):
        s = model.step_casadi(s, inputs[min(k, n_c - 1)])
        states.append(s)
    return ca.horzcat(*states)


class CoverageNmpc:
    """NMPC of one agent (leader if ``index == 0``) of an N-agent swarm.

    Constructors store, methods work: the warm start and the last applied input are the only
    state kept between samples, and `reset()` clears them.
    """

    def __init__(
        self,
        *,
        index: int,
        n_agents: int,
        limits: AgentLimits,
        model: SingleIntegrator,
        n_p: int,
        n_c: int,
        r_overlap: float,
        r_safe: float,
        tan_half_aperture: float,
        smooth_eps: float,
        collision_penalty: float,
        backend: Backend = "rti",
    ) -> None:
        self.index = index
        self.n_agents = n_agents
        self.limits = limits
        self.model = model
        self.ts = model.ts
        self.n_p = n_p
        self.n_c = n_c
        self.is_leader = index == 0
        build = self._leader_problem if self.is_leader else self._follower_problem
        self.problem = build(
            r_overlap=r_overlap,
            r_safe=r_safe,
            tan_half=tan_half_aperture,
            eps=smooth_eps,
            penalty=collision_penalty,
        )
        self.solver: NmpcSolver = make_solver(self.problem, backend)
        self.reset()

    # ----------------------------------------------------------------- problem statement
    def _input_block(self):
        u = ca.SX.sym("u", 3, self.n_c)
        return u, [u[:, k] for k in range(self.n_c)]

    def _common_terms(self, s0, u_prev, z_ref, w_z, w_u, w_du, inputs, states):
        """Residuals of J_z, J_u, J_du and rows of (4.4), (4.7): shared by both roles."""
        res = [ca.sqrt(2 * w_z) * (states[2, :].T - z_ref)]
        g, lbg, ubg = [], [], []
        previous = u_prev
        for u_k in inputs:
            res.append(ca.sqrt(2 * w_u) * u_k)
            res.append(ca.sqrt(2 * w_du) * (u_k - previous))
            if np.isfinite(self.limits.du_max):  # (4.7); ch. 5 omits it (Sec. 5.2)
                g.append(u_k - previous)
                lbg.append(-self.limits.du_max * ca.DM.ones(3))
                ubg.append(self.limits.du_max * ca.DM.ones(3))
            previous = u_k
        g.append(states[2, :].T)
        lbg.append(self.limits.z_min * ca.DM.ones(self.n_p))
        ubg.append(self.limits.z_max * ca.DM.ones(self.n_p))
        return res, g, lbg, ubg

    def _input_bounds(self):
        lim = self.limits
        one = [lim.uxy_max, lim.uxy_max, lim.uz_max]
        ub = ca.DM(one * self.n_c)
        return -ub, ub

    def _assemble(self, u, extra, extra_cost, p, res, g, lbg, ubg) -> NlpProblem:
        """w = [inputs, extra] with extra >= 0 costing `extra_cost` each (linearly): the
        epigraph variables of the leader, the collision slacks of a follower."""
        lbu, ubu = self._input_bounds()
        n_extra = int(extra.numel())
        return NlpProblem(
            w=ca.vertcat(ca.vec(u), extra),
            p=p,
            residuals=ca.vertcat(*res),
            linear_cost=ca.vertcat(ca.SX.zeros(3 * self.n_c), extra_cost * ca.SX.ones(n_extra)),
            g=ca.vertcat(*g),
            lbg=ca.vertcat(*lbg),
            ubg=ca.vertcat(*ubg),
            lbw=ca.vertcat(lbu, ca.DM.zeros(n_extra)),
            ubw=ca.vertcat(ubu, np.inf * ca.DM.ones(n_extra)),
        )

    def _leader_problem(self, **_) -> NlpProblem:
        n_p = self.n_p
        s0, u_prev = ca.SX.sym("s0", 3), ca.SX.sym("u_prev", 3)
        z_ref = ca.SX.sym("z_ref")
        x_ref = ca.SX.sym("x_ref", 2, n_p)  # path reference X-bar(t+k), k = 1..Np
        weights = ca.SX.sym("weights", len(LEADER_WEIGHT_NAMES))
        w_p, w_z, w_u, w_du = (weights[i] for i in range(4))
        u, inputs = self._input_block()
        t_epi = ca.SX.sym("t", n_p)
        states = _predict(self.model, s0, inputs, n_p=n_p)
        res, g, lbg, ubg = self._common_terms(s0, u_prev, z_ref, w_z, w_u, w_du, inputs, states)
        err = states[:2, :] - x_ref
        for k in range(n_p):  # epigraph of ||X - X-bar||_inf, Eq. (4.11)
            g.append(ca.vertcat(err[:, k] - t_epi[k], -err[:, k] - t_epi[k]))
            lbg.append(-np.inf * ca.DM.ones(4))
            ubg.append(ca.DM.zeros(4))
        p = ca.vertcat(s0, u_prev, z_ref, ca.vec(x_ref), weights)
        return self._assemble(u, t_epi, w_p, p, res, g, lbg, ubg)

    def _follower_problem(self, *, r_overlap, r_safe, tan_half, eps, penalty) -> NlpProblem:
        n_p, n_o = self.n_p, self.n_agents - 1
        s0, u_prev = ca.SX.sym("s0", 3), ca.SX.sym("u_prev", 3)
        z_ref = ca.SX.sym("z_ref")
        weights = ca.SX.sym("weights", len(FOLLOWER_WEIGHT_NAMES))
        w_l, w_z, w_u, w_du, w_f = (weights[i] for i in range(5))
        # Predictions of the other agents (leader first), X_j(t+k), k = 1..Np, from the
        # previous sample's broadcast; `neighbour` masks the actuation-graph neighbours of J_f.
        others = [ca.SX.sym(f"other{j}", 3, n_p) for j in range(n_o)]
        neighbour = ca.SX.sym("neighbour", n_o)
        u, inputs = self._input_block()
        slack = ca.SX.sym("slack", n_o)
        states = _predict(self.model, s0, inputs, n_p=n_p)
        res, g, lbg, ubg = self._common_terms(s0, u_prev, z_ref, w_z, w_u, w_du, inputs, states)

        def overlap_residual(other):  # ||X_i - X_j||_inf - r (R_i + R_j), Eqs. (4.15), (4.18)
            d = states[:2, :] - other[:2, :]
            norm = smooth_inf_norm(d[0, :], d[1, :], eps)
            return (norm - r_overlap * tan_half * (states[2, :] + other[2, :])).T

        res.append(ca.sqrt(2 * w_l) * overlap_residual(others[0]))
        for j, other in enumerate(others):
            res.append(ca.sqrt(2 * w_f * neighbour[j]) * overlap_residual(other))
            d = states[:2, :] - other[:2, :]
            dist = ca.sqrt(d[0, :] ** 2 + d[1, :] ** 2 + eps * eps)
            g.append(dist.T + slack[j])  # (4.5), softened
            lbg.append(2 * r_safe * ca.DM.ones(n_p))
            ubg.append(np.inf * ca.DM.ones(n_p))
        # A small quadratic slack term keeps the QP strictly convex; the linear one is exact.
        res.append(np.sqrt(2 * penalty) * slack)
        p = ca.vertcat(s0, u_prev, z_ref, weights, *[ca.vec(o) for o in others], neighbour)
        return self._assemble(u, slack, penalty, p, res, g, lbg, ubg)

    # ----------------------------------------------------------------------- runtime
    def reset(self) -> None:
        """Forget the warm start and the last input (agent at rest)."""
        self._w = np.zeros(self.problem.n_w)
        self._u_prev = np.zeros(3)
        self._failures_in_a_row = 0
        self._warned = False

    def parameters(
        self,
        s0: np.ndarray,
        z_ref: float,
        weights: np.ndarray,
        *,
        path_ref: np.ndarray | None = None,
        others: np.ndarray | None = None,
        neighbour_mask: np.ndarray | None = None,
    ) -> np.ndarray:
        """Parameter vector p of this agent's problem.

        s0 (3,) m; z_ref m; weights in the order of LEADER/FOLLOWER_WEIGHT_NAMES;
        leader: path_ref (Np, 2) m; follower: others (N-1, Np, 3) m (leader first) and
        neighbour_mask (N-1,) in {0, 1}.
        """
        head = [s0, self._u_prev, [z_ref]]
        if self.is_leader:
            return np.concatenate([*head, np.ravel(path_ref), weights])
        # CasADi vec() is column-major: each (3, Np) block flattens state-by-state per k.
        return np.concatenate([*head, weights, np.ravel(others), neighbour_mask])

    def _warm_start(self) -> np.ndarray:
        """Shift the previous solution one sample (inputs beyond Nc are held)."""
        w = self._w.copy()
        u = w[: 3 * self.n_c].reshape(self.n_c, 3)
        u[:-1] = u[1:].copy()
        w[: 3 * self.n_c] = u.ravel()
        return w

    def compute(self, p: np.ndarray) -> tuple[np.ndarray, bool]:
        """Solve once for parameters `p`; return the input to apply (3,) and solver success.

        A failed solve falls back to the shifted previous plan; once that plan is used up
        (Nc failures in a row) the agent brakes towards hover within |Delta u| <= du_max.
        """
        w0 = self._warm_start()
        result = self.solver.solve(w0, p)
        if result.success:
            self._w = result.w
            self._failures_in_a_row = 0
            u = result.w[:3]
        else:
            self._failures_in_a_row += 1
            self._w = w0
            if not self._warned:
                self._warned = True
                warnings.warn(
                    f"agent {self.index}: NMPC solve failed ({result.status}); applying the "
                    "shifted previous plan (further failures are counted, not reported)",
                    SolverFallbackWarning,
                    stacklevel=2,
                )
            if self._failures_in_a_row < self.n_c:
                u = w0[:3]
            else:
                u = self._u_prev - np.clip(self._u_prev, -self.limits.du_max, self.limits.du_max)
        self._u_prev = np.array(u, dtype=float)
        return self._u_prev, result.success

    def applied(self, u: np.ndarray) -> None:
        """Record the input actually applied (the safety filter may have changed the one
        `compute` returned): the next solve's Delta u bound (4.7) and J_du start from it."""
        self._u_prev = np.array(u, dtype=float)

    def planned_inputs(self) -> np.ndarray:
        """The current plan u(t..t+Nc-1), (Nc, 3) m/s."""
        return self._w[: 3 * self.n_c].reshape(self.n_c, 3)

    def predicted_states(self, s0: np.ndarray, n_steps: int) -> np.ndarray:
        """States s(t+1..t+n_steps) of the current plan from s0, inputs held after Nc; (n, 3).

        The first input is the one applied (see `applied`), the rest the plan's."""
        u = self.planned_inputs().copy()
        u[0] = self._u_prev
        return self.model.rollout(s0, u[np.minimum(np.arange(n_steps), self.n_c - 1)])
