"""Per-agent coverage NMPC of the leader-follower swarm, thesis Sec. 4.2-4.4, in stage form.

Each agent i solves, every sample, Eqs. (4.2)-(4.7) for the single integrator (4.1) with the
cost of its role and of the swarm state (Sec. 4.3):

- leader, tracking  J_1,T = w_p J_p + w_z J_z + w_u J_u + w_du J_du        (4.9)
- follower, tracking J_i,T = w_l J_l + w_z J_z + w_u J_u + w_du J_du       (4.10)
- leader, recovery  J_1,S = w_z J_z + w_u J_u + w_du J_du                  (4.16)
- follower, recovery J_i,S = w_l J_l + w_z J_z + w_f J_f                   (4.17)

The problem is stated once per role and settings as a `StageOcp` (`controllers.ocp`), the form
every backend solves (`nmpc.backend`: rti, exact, acados), and solved through the one `Mpc`
(`controllers.mpc`) with its fallback policy. The weights are parameters, so switching state
never rebuilds a solver and the RTI warm start carries over; every agent of a role shares the
problem (and its compiled functions).

Stage form. State x = [s, u_prev] (6): the position (4.1) and the input applied at the previous
sample, so J_du (4.14) and the rate bound (4.7) are stage-wise (cost coupling across stages is
what structure-exploiting solvers mishandle). Inputs u_l over the control horizon N_c, then held
(`StageOcp.control_horizon`: the thesis' u(t+k) = u(t+N_c-1), k >= N_c). Stage l costs the
state x_l (J_z, J_l, J_f at l = 1..Np-1, the terminal cost at Np) and the input u_l (J_u, J_du
at l < N_c): the stage-varying W_l of the stage form is 1 where the thesis' sums reach and 0
where they do not, and the role's weights (4.9)-(4.17) are parameters inside the residuals.

Reformulations (the thesis' costs are non-smooth):

- J_p (4.11), a sum of infinity norms, is written exactly with epigraph variables: the
  leader's input carries t_l, with t_l >= |e_x|, t_l >= |e_y| for e = X(t+l+1) - X-bar(t+l+1)
  (hard stage rows g), and the linear stage cost w_p t_l.
- J_l (4.15) and J_f (4.18) square (||.||_inf - c), which is not convex in the norm, so an
  epigraph would change the cost (it could not penalise being too close). They use a smooth
  infinity norm instead: |a| ~ sqrt(a^2 + eps^2) and max(a, b) ~ (a + b + sqrt((a-b)^2 + eps^2))/2,
  which over-estimates ||.||_inf by at most 1.5 eps (eps = ``nmpc.smooth_eps_m``).
- The 2-norms of J_z, J_u, J_du (4.12)-(4.14) are read as squared norms, the standard quadratic
  MPC cost (MATLAB's nlmpc, which the thesis used, weights squared errors); J_z of a scalar
  would otherwise be an absolute value.
- The collision constraint (4.5) is kept for followers against every other agent's broadcast
  prediction, softened by one slack per neighbour with an exact (linear) penalty (the soft rows
  h of the stage form), so a QP is never infeasible; `min_distance_m` in the metrics reports
  what was achieved.

The reference altitude is the one mapped from the bandwidth measured at the agent's current
position (a measurable disturbance, Sec. 4.5), held over the horizon.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mascot.controllers.mpc import Mpc, MpcBackend
from mascot.controllers.ocp import OcpSolution, StageOcp
from mascot.controllers.qp import QpName
from mascot.models.dynamics import SingleIntegrator

__all__ = [
    "AgentLimits",
    "CoverageNmpc",
    "CoverageSettings",
    "FOLLOWER_WEIGHT_NAMES",
    "LEADER_WEIGHT_NAMES",
    "coverage_ocp",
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


@dataclass(frozen=True)
class CoverageSettings:
    """What fixes one agent's problem: its role, the swarm's size, the horizons, its limits,
    the model (the plant's own object) and the constants of (4.5), (4.15), (4.18)."""

    leader: bool
    n_agents: int
    model: SingleIntegrator
    limits: AgentLimits
    n_p: int
    n_c: int
    r_overlap: float
    r_safe: float
    tan_half_aperture: float
    smooth_eps: float
    collision_penalty: float


def smooth_inf_norm(dx, dy, eps: float):
    """Smooth over-estimate of max(|dx|, |dy|), error in [0, 1.5 eps] (see module docstring)."""
    ax = ca.sqrt(dx * dx + eps * eps)
    ay = ca.sqrt(dy * dy + eps * eps)
    return 0.5 * (ax + ay + ca.sqrt((ax - ay) ** 2 + eps * eps))


@functools.lru_cache(maxsize=32)
def coverage_ocp(cfg: CoverageSettings) -> StageOcp:
    """The stage-form problem of one agent (module docstring), stated once per settings.

    Stage parameter p_l: leader [z_ref, w_p, w_z, w_u, w_du, X-bar(t+l+1) (2)]; follower
    [z_ref, w_l, w_z, w_u, w_du, w_f, the others' predicted positions at t+l (3 (N-1), leader
    first), the actuation-graph mask (N-1)]. Residuals y = [the state's (J_z, J_l, J_f), the
    input's (J_u, J_du)].
    """
    lim, model = cfg.limits, cfg.model
    x = ca.SX.sym("x", 6)
    s, u_prev = x[:3], x[3:]
    n_u = 4 if cfg.leader else 3
    u = ca.SX.sym("u", n_u)
    v = u[:3]
    n_o = cfg.n_agents - 1
    n_w = len(LEADER_WEIGHT_NAMES if cfg.leader else FOLLOWER_WEIGHT_NAMES)
    p = ca.SX.sym("p", 1 + n_w + (2 if cfg.leader else 4 * n_o))
    z_ref, wts = p[0], [p[1 + i] for i in range(n_w)]
    x_next = ca.vertcat(model.step_casadi(s, v), v)
    rate = [] if not np.isfinite(lim.du_max) else [v - u_prev]  # (4.7)
    box_u = [lim.uxy_max, lim.uxy_max, lim.uz_max]

    if cfg.leader:
        w_p, w_z, w_u, w_du = wts
        state_res = [ca.sqrt(w_z) * (s[2] - z_ref)]
        y = ca.vertcat(*state_res, ca.sqrt(w_u) * v, ca.sqrt(w_du) * (v - u_prev))
        y_e = ca.vertcat(*state_res)
        t, ref = u[3], p[1 + n_w : 3 + n_w]
        e = model.step_casadi(s, v)[:2] - ref  # X(t+l+1) - X-bar(t+l+1), Eq. (4.11)
        g = ca.vertcat(*rate, t - e[0], t + e[0], t - e[1], t + e[1])
        n_rate = 3 * len(rate)
        lbg = np.concatenate([np.full(n_rate, -lim.du_max), np.zeros(4)])
        ubg = np.concatenate([np.full(n_rate, lim.du_max), np.full(4, np.inf)])
        h, pen = ca.SX(0, 1), np.zeros(0)
        lbu, ubu = np.array([*(-b for b in box_u), 0.0]), np.array([*box_u, np.inf])
        c = w_p * t
    else:
        w_l, w_z, w_u, w_du, w_f = wts
        others = [p[1 + n_w + 3 * j : 4 + n_w + 3 * j] for j in range(n_o)]
        mask = p[1 + n_w + 3 * n_o :]

        def overlap(other):  # ||X_i - X_j||_inf - r (R_i + R_j), Eqs. (4.15), (4.18)
            norm = smooth_inf_norm(s[0] - other[0], s[1] - other[1], cfg.smooth_eps)
            return norm - cfg.r_overlap * cfg.tan_half_aperture * (s[2] + other[2])

        state_res = [
            ca.sqrt(w_z) * (s[2] - z_ref),
            ca.sqrt(w_l) * overlap(others[0]),
            *(ca.sqrt(w_f * mask[j]) * overlap(o) for j, o in enumerate(others)),
        ]
        y = ca.vertcat(*state_res, ca.sqrt(w_u) * v, ca.sqrt(w_du) * (v - u_prev))
        y_e = ca.vertcat(*state_res)
        g = ca.vertcat(*rate)
        lbg, ubg = np.full(3 * len(rate), -lim.du_max), np.full(3 * len(rate), lim.du_max)

        def dist(o):  # (4.5), softened
            return ca.sqrt((s[0] - o[0]) ** 2 + (s[1] - o[1]) ** 2 + cfg.smooth_eps**2)

        h = ca.vertcat(*(dist(o) - 2 * cfg.r_safe for o in others))
        pen = np.full(n_o, cfg.collision_penalty)
        lbu, ubu = -np.array(box_u), np.array(box_u)
        c = None
    # W_l: the state's residuals from stage 1 on (stage 0 is the measured state), the input's
    # within the control horizon (inputs after it are held, Eq. (4.13) sums k < N_c).
    stage = np.arange(cfg.n_p)[:, None]
    w = np.hstack(
        [np.broadcast_to(stage >= 1, (cfg.n_p, len(state_res))),
         np.broadcast_to(stage < cfg.n_c, (cfg.n_p, 6))]
    ).astype(float)  # fmt: skip
    return StageOcp(
        x=x,
        u=u,
        p=p,
        x_next=x_next,
        y=y,
        w=w,
        y_e=y_e,
        w_e=np.ones(int(y_e.numel())),
        h=h,
        z1=pen,
        # A small quadratic slack term keeps the QP strictly convex; the linear one is exact.
        z2=pen,
        lbu=lbu,
        ubu=ubu,
        idxbx=(2,),
        lbx=np.array([lim.z_min]),
        ubx=np.array([lim.z_max]),
        horizon=cfg.n_p,
        g=g,
        lbg=lbg,
        ubg=ubg,
        c=c,
        control_horizon=cfg.n_c,
        held=(0, 1, 2),
    )


class CoverageNmpc:
    """NMPC of one agent (leader if ``index == 0``) of an N-agent swarm.

    Constructors store, methods work: the solver's warm start, its failures and the last
    applied input are the only state kept between samples, and `reset()` clears them.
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
        backend: MpcBackend = "rti",
        qp: QpName = "piqp",
        levenberg_marquardt: float = 0.0,
    ) -> None:
        self.index = index
        self.n_agents = n_agents
        self.limits = limits
        self.model = model
        self.ts = model.ts
        self.n_p = n_p
        self.n_c = n_c
        self.is_leader = index == 0
        settings = CoverageSettings(
            leader=self.is_leader,
            n_agents=n_agents,
            model=model,
            limits=limits,
            n_p=n_p,
            n_c=n_c,
            r_overlap=r_overlap,
            r_safe=r_safe,
            tan_half_aperture=tan_half_aperture,
            smooth_eps=smooth_eps,
            collision_penalty=collision_penalty,
        )
        self.ocp_settings = settings
        self.ocp = coverage_ocp(settings)
        n_u = self.ocp.n_u
        rate = np.full(n_u, np.inf)
        rate[:3] = limits.du_max if np.isfinite(limits.du_max) else np.inf
        # Braking after failed solves: towards hover at the rate bound (4.7), at once without.
        # The agent rolls its broadcast plan out itself (from the input it applied).
        self.mpc = Mpc(
            self.ocp,
            backend,
            qp=qp,
            hold=np.zeros(n_u),
            rate=rate,
            states=False,
            levenberg_marquardt=levenberg_marquardt,
        )
        self._x0 = np.zeros(6)
        self.reset()

    def reset(self) -> None:
        """Forget the warm start and the last input (agent at rest)."""
        self.mpc.reset()
        self._u_prev = np.zeros(3)
        self._inputs = np.zeros((self.n_p, 3))

    def parameters(
        self,
        z_ref: float,
        weights: np.ndarray,
        *,
        path_ref: np.ndarray | None = None,
        others: np.ndarray | None = None,
        neighbour_mask: np.ndarray | None = None,
    ) -> np.ndarray:
        """Stage parameters (Np+1, n_p) of this agent's problem.

        z_ref m; weights in the order of LEADER/FOLLOWER_WEIGHT_NAMES; leader: path_ref
        X-bar(t+1..t+Np) (Np, 2) m; follower: others X_j(t+1..t+Np) (N-1, Np, 3) m (leader
        first) and neighbour_mask (N-1,) in {0, 1}.
        """
        n = self.n_p + 1
        head = np.tile(np.concatenate([[z_ref], weights]), (n, 1))
        if self.is_leader:
            # Stage l's epigraph rows bound the state at l + 1; the last stage has none.
            ref = np.vstack([path_ref, path_ref[-1:]])
            return np.hstack([head, ref])
        # Stage l holds the others at t + l (stage 0, which costs nothing of the state, t + 1).
        at = np.concatenate([others[:, :1], others], axis=1)  # (N-1, Np+1, 3)
        flat = np.transpose(at, (1, 0, 2)).reshape(n, -1)
        return np.hstack([head, flat, np.tile(neighbour_mask, (n, 1))])

    def compute(self, s0: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, bool]:
        """Solve once from the measured position s0 (3,) m with stage parameters `params`;
        return the input to apply (3,) and solver success (a failure is the fallback's input,
        `controllers.mpc`)."""
        self._x0[:3] = s0
        self._x0[3:] = self._u_prev
        sol: OcpSolution = self.mpc.solve(self._x0, params)
        self._inputs = sol.inputs[:, :3]
        self._u_prev = np.array(self._inputs[0], dtype=float)
        return self._u_prev, sol.success

    def applied(self, u: np.ndarray) -> None:
        """Record the input actually applied (the safety filter may have changed the one
        `compute` returned): the next solve's Delta u bound (4.7) and J_du start from it."""
        self._u_prev = np.array(u, dtype=float)
        self.mpc.applied(self._u_prev)

    def planned_inputs(self) -> np.ndarray:
        """The current plan u(t..t+Np-1), (Np, 3) m/s (held after Nc)."""
        return self._inputs

    def predicted_states(self, s0: np.ndarray, n_steps: int) -> np.ndarray:
        """States s(t+1..t+n_steps) of the current plan from s0, the last input held; (n, 3).

        The first input is the one applied (see `applied`), the rest the plan's."""
        u = self._inputs.copy()
        u[0] = self._u_prev
        return self.model.rollout(s0, u[np.minimum(np.arange(n_steps), self.n_p - 1)])
