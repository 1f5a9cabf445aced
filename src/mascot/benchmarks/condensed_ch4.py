"""The ch. 4 NMPC as mascot stated it before the stage form: one NLP per agent, condensed by
hand over the control horizon (the inputs u_0..u_{Nc-1} and the epigraph variables or slacks
as its variables), solved by the same RTI backend. Kept only as the baseline `mascot bench`
times the stage-form NMPC (`controllers.coverage_nmpc`) against, on the same problems in the
same run; nothing else uses it.

`CondensedNmpc(settings)` solves the problem of a `CoverageSettings` from the stage form's own
inputs (x0 = [s0, u_prev] and its stage parameters), so both are fed the same sequence.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from mascot.controllers.coverage_nmpc import (
    FOLLOWER_WEIGHT_NAMES,
    LEADER_WEIGHT_NAMES,
    CoverageSettings,
    smooth_inf_norm,
)
from mascot.controllers.nmpc import NlpProblem, RtiSolver

__all__ = ["CondensedNmpc"]


class CondensedNmpc:
    """The hand-condensed problem (4.2)-(4.18) of one agent, one RTI step per `solve`."""

    def __init__(self, cfg: CoverageSettings) -> None:
        self.cfg = cfg
        self.problem = self._leader() if cfg.leader else self._follower()
        self.solver = RtiSolver(self.problem, qp="piqp")
        self._w = np.zeros(self.problem.n_w)

    def _inputs(self):
        u = ca.SX.sym("u", 3, self.cfg.n_c)
        return u, [u[:, k] for k in range(self.cfg.n_c)]

    def _states(self, s0, inputs):
        """s(t+1..t+Np) with the inputs held after the control horizon, (3, Np)."""
        states, s = [], s0
        for k in range(self.cfg.n_p):
            s = self.cfg.model.step_casadi(s, inputs[min(k, len(inputs) - 1)])
            states.append(s)
        return ca.horzcat(*states)

    def _common(self, u_prev, z_ref, w_z, w_u, w_du, inputs, states):
        lim, n_p = self.cfg.limits, self.cfg.n_p
        res = [ca.sqrt(2 * w_z) * (states[2, :].T - z_ref)]
        g, lbg, ubg = [], [], []
        previous = u_prev
        for u_k in inputs:
            res.append(ca.sqrt(2 * w_u) * u_k)
            res.append(ca.sqrt(2 * w_du) * (u_k - previous))
            if np.isfinite(lim.du_max):
                g.append(u_k - previous)
                lbg.append(-lim.du_max * ca.DM.ones(3))
                ubg.append(lim.du_max * ca.DM.ones(3))
            previous = u_k
        g.append(states[2, :].T)
        lbg.append(lim.z_min * ca.DM.ones(n_p))
        ubg.append(lim.z_max * ca.DM.ones(n_p))
        return res, g, lbg, ubg

    def _assemble(self, u, extra, extra_cost, p, res, g, lbg, ubg) -> NlpProblem:
        lim, n_c = self.cfg.limits, self.cfg.n_c
        ub = ca.DM([lim.uxy_max, lim.uxy_max, lim.uz_max] * n_c)
        n_extra = int(extra.numel())
        return NlpProblem(
            w=ca.vertcat(ca.vec(u), extra),
            p=p,
            residuals=ca.vertcat(*res),
            linear_cost=ca.vertcat(ca.SX.zeros(3 * n_c), extra_cost * ca.SX.ones(n_extra)),
            g=ca.vertcat(*g),
            lbg=ca.vertcat(*lbg),
            ubg=ca.vertcat(*ubg),
            lbw=ca.vertcat(-ub, ca.DM.zeros(n_extra)),
            ubw=ca.vertcat(ub, np.inf * ca.DM.ones(n_extra)),
        )

    def _leader(self) -> NlpProblem:
        n_p = self.cfg.n_p
        s0, u_prev, z_ref = ca.SX.sym("s0", 3), ca.SX.sym("u_prev", 3), ca.SX.sym("z_ref")
        x_ref = ca.SX.sym("x_ref", 2, n_p)
        weights = ca.SX.sym("weights", len(LEADER_WEIGHT_NAMES))
        w_p, w_z, w_u, w_du = (weights[i] for i in range(4))
        u, inputs = self._inputs()
        t_epi = ca.SX.sym("t", n_p)
        states = self._states(s0, inputs)
        res, g, lbg, ubg = self._common(u_prev, z_ref, w_z, w_u, w_du, inputs, states)
        err = states[:2, :] - x_ref
        for k in range(n_p):
            g.append(ca.vertcat(err[:, k] - t_epi[k], -err[:, k] - t_epi[k]))
            lbg.append(-np.inf * ca.DM.ones(4))
            ubg.append(ca.DM.zeros(4))
        p = ca.vertcat(s0, u_prev, z_ref, ca.vec(x_ref), weights)
        return self._assemble(u, t_epi, w_p, p, res, g, lbg, ubg)

    def _follower(self) -> NlpProblem:
        cfg, n_p = self.cfg, self.cfg.n_p
        n_o = cfg.n_agents - 1
        s0, u_prev, z_ref = ca.SX.sym("s0", 3), ca.SX.sym("u_prev", 3), ca.SX.sym("z_ref")
        weights = ca.SX.sym("weights", len(FOLLOWER_WEIGHT_NAMES))
        w_l, w_z, w_u, w_du, w_f = (weights[i] for i in range(5))
        others = [ca.SX.sym(f"other{j}", 3, n_p) for j in range(n_o)]
        neighbour = ca.SX.sym("neighbour", n_o)
        u, inputs = self._inputs()
        slack = ca.SX.sym("slack", n_o)
        states = self._states(s0, inputs)
        res, g, lbg, ubg = self._common(u_prev, z_ref, w_z, w_u, w_du, inputs, states)
        eps = cfg.smooth_eps

        def overlap(other):
            d = states[:2, :] - other[:2, :]
            norm = smooth_inf_norm(d[0, :], d[1, :], eps)
            return (norm - cfg.r_overlap * cfg.tan_half_aperture * (states[2, :] + other[2, :])).T

        res.append(ca.sqrt(2 * w_l) * overlap(others[0]))
        for j, other in enumerate(others):
            res.append(ca.sqrt(2 * w_f * neighbour[j]) * overlap(other))
            d = states[:2, :] - other[:2, :]
            g.append(ca.sqrt(d[0, :] ** 2 + d[1, :] ** 2 + eps * eps).T + slack[j])
            lbg.append(2 * cfg.r_safe * ca.DM.ones(n_p))
            ubg.append(np.inf * ca.DM.ones(n_p))
        res.append(np.sqrt(2 * cfg.collision_penalty) * slack)
        p = ca.vertcat(s0, u_prev, z_ref, weights, *[ca.vec(o) for o in others], neighbour)
        return self._assemble(u, slack, cfg.collision_penalty, p, res, g, lbg, ubg)

    def parameters(self, x0: np.ndarray, stage: np.ndarray) -> np.ndarray:
        """This problem's parameter vector from the stage form's x0 and stage parameters."""
        n_w = len(LEADER_WEIGHT_NAMES if self.cfg.leader else FOLLOWER_WEIGHT_NAMES)
        head = [x0[:3], x0[3:], stage[0, :1]]
        weights = stage[0, 1 : 1 + n_w]
        if self.cfg.leader:
            ref = stage[:-1, 1 + n_w : 3 + n_w]  # X-bar(t+1..t+Np), (Np, 2)
            return np.concatenate([*head, ref.ravel(), weights])
        n_o = self.cfg.n_agents - 1
        others = stage[1:, 1 + n_w : 1 + n_w + 3 * n_o].reshape(self.cfg.n_p, n_o, 3)
        mask = stage[0, 1 + n_w + 3 * n_o :]
        return np.concatenate([*head, weights, np.transpose(others, (1, 0, 2)).ravel(), mask])

    def solve(self, x0: np.ndarray, stage: np.ndarray) -> np.ndarray:
        """One RTI step, warm-started by the previous solution shifted; the first input."""
        w0 = self._w.copy()
        u = w0[: 3 * self.cfg.n_c].reshape(self.cfg.n_c, 3)
        u[:-1] = u[1:].copy()
        w0[: 3 * self.cfg.n_c] = u.ravel()
        result = self.solver.solve(w0, self.parameters(x0, stage))
        self._w = result.w if result.success else w0
        return self._w[:3]
