"""The local NMPC of one drone of the event-triggered DMPC swarm, thesis Sec. 6.5, in stage form.

Problem (6.7): the velocity-lag quadrotor (6.1)-(6.4), |u|_inf <= v_max (6.7d), the altitude
band (6.7e) (soft, heavily penalised), soft pairwise collision constraints against each
neighbour's assumed trajectory ||p_l - p_j,l||^2 >= d_min^2 - s (6.12) with an L1 + L2 slack
penalty, and one of two nonlinear least-squares costs (6.9):

- standard (experiments B, C), residual (6.8): y = [p - p_ref, v - v_ref, u - v_ref, Delta u]
  (12), weights diag(Q_p, Q_v, R, S); terminal [p - p_ref, v - v_ref] weighted
  gamma_e diag(Q_p, Q_v);
- bandwidth-aware (experiment A), residual (6.10): y = [p_x - r_x, p_y - r_y, p_z - H(b),
  p_z - z_cov, v - v_ref, u - v_ref, Delta u, s_bw] (14) with weights w_xy, w_z, w_cov, Q_v, R,
  S, w_bw, and the soft bandwidth-altitude constraint alpha_b p_z^2 - b <= s_bw, s_bw >= 0
  (6.11); terminal the first seven entries, weighted gamma_e. The vertical velocity reference
  is 0 here: the altitude tracks H(b), not the leader.

y_ref of (6.9) is [p_ref; v_ref; v_ref; 0]: the thesis prints v_ref = 0 (the leader's
y_ref = [p_bar; 0; 0; 0]), which makes every plan brake towards the end of its horizon;
with a velocity reference along the horizon (the leader's path rate, a follower's from the
leader's broadcast plan, `formation.feedforward`) the input reference is the same velocity,
the steady state of the lag (6.3). v_ref = 0 is the printed reading, exactly.

Written as a `StageOcp` (mascot.controllers.ocp), so every backend solves this one statement.
Two reformulations, both exact:

- Delta u needs the previous input: the state is augmented, x = [p, v, u_prev] (9), with
  u_prev+ = u (cost coupling across stages is what structure-exploiting solvers mishandle).
- The thesis adds s_bw as a fourth input penalised by w_bw s_bw^2 under a hard (6.11). Its
  optimal value is max(0, alpha_b p_z^2 - b), so the residual entry is written as that hinge:
  the same cost, one input fewer per stage.

Stage parameter p_l (layout `StageParams`): reference position (3), reference velocity (3),
H(b) (1), measured bandwidth b (1), d_min^2 (1), the K neighbours' assumed positions (3 K).
An absent neighbour (pruned, or not heard yet) is placed `FAR_M` away, where its constraint
is inactive.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from mascot.controllers.ocp import StageOcp
from mascot.models.dynamics import VelocityLag

__all__ = ["FAR_M", "DmpcSettings", "StageParams", "dmpc_ocp"]

# Where an absent neighbour is put: farther than any mission reaches, so (6.12) is inactive.
FAR_M = 1.0e4
# Slack penalty of the altitude band (6.7e), per m and per m^2: 100 times the tracking weights.
ALTITUDE_PENALTY = 1.0e4


@dataclass(frozen=True)
class DmpcSettings:
    """Everything that fixes one agent's problem (Table 6.2 gives the thesis' values).

    horizon H_P; model: the velocity-lag model (6.1)-(6.4) (Ts, tau), the object the plant
    integrates too; v_max m/s; z_min, z_max m (6.7e); neighbours K; bandwidth_aware
    selects (6.10) over (6.8); q_p, q_v, r, s, gamma_e the weights of (6.9); w_xy, w_z, w_cov,
    w_bw the extra ones of (6.10); alpha_b (bandwidth unit)/m^2 of (6.11); z_cov m the coverage
    altitude; collision_l1 per m^2, collision_l2 per m^4 the slack penalties of (6.12).
    """

    horizon: int
    model: VelocityLag
    v_max: float
    z_min: float
    z_max: float
    neighbours: int
    bandwidth_aware: bool
    q_p: float
    q_v: float
    r: float
    s: float
    gamma_e: float
    w_xy: float
    w_z: float
    w_cov: float
    w_bw: float
    alpha_b: float
    z_cov: float
    collision_l1: float
    collision_l2: float


@dataclass(frozen=True)
class StageParams:
    """Layout of the stage parameter vector."""

    neighbours: int
    REF = slice(0, 3)
    V_REF = slice(3, 6)
    Z_BW = 6
    BANDWIDTH = 7
    D_MIN2 = 8
    HEAD = 9

    @property
    def size(self) -> int:
        return self.HEAD + 3 * self.neighbours

    def pack(
        self,
        ref: np.ndarray,
        v_ref: np.ndarray,
        z_bw: float,
        bandwidth: float,
        d_min: float | np.ndarray,
        others: np.ndarray,
    ) -> np.ndarray:
        """(H+1, n_p) stage parameters from the reference positions and velocities (H+1, 3),
        H(b) m, b, the inflated distance d_min m (one, or one per stage) and the neighbours'
        positions (K, H+1, 3)."""
        n = len(ref)
        out = np.empty((n, self.size))
        out[:, self.REF] = ref
        out[:, self.V_REF] = v_ref
        out[:, self.Z_BW] = z_bw
        out[:, self.BANDWIDTH] = bandwidth
        out[:, self.D_MIN2] = np.square(d_min)
        out[:, self.HEAD :] = np.transpose(others, (1, 0, 2)).reshape(n, -1)
        return out


@functools.lru_cache(maxsize=32)
def dmpc_ocp(cfg: DmpcSettings) -> StageOcp:
    """The stage-form problem (6.7) with the cost (6.8) or (6.10) for `cfg`, stated once per
    settings (every agent of a swarm, every run of a study, shares it)."""
    lag = cfg.model
    layout = StageParams(cfg.neighbours)
    x = ca.SX.sym("x", 9)
    u = ca.SX.sym("u", 3)
    p = ca.SX.sym("p", layout.size)
    pos, vel, u_prev = x[0:3], x[3:6], x[6:9]
    ref, v_ref = p[layout.REF], p[layout.V_REF]
    x_next = ca.vertcat(lag.step_casadi(x[0:6], u), u)
    du = u - u_prev
    if cfg.bandwidth_aware:
        z = pos[2]
        v_ref = ca.vertcat(v_ref[0], v_ref[1], 0.0)
        tracking = ca.vertcat(
            pos[0] - ref[0], pos[1] - ref[1], z - p[layout.Z_BW], z - cfg.z_cov, vel - v_ref
        )
        w_track = [cfg.w_xy, cfg.w_xy, cfg.w_z, cfg.w_cov, cfg.q_v, cfg.q_v, cfg.q_v]
        s_bw = ca.fmax(0.0, cfg.alpha_b * z * z - p[layout.BANDWIDTH])
        y = ca.vertcat(tracking, u - v_ref, du, s_bw)
        w = [*w_track, *[cfg.r] * 3, *[cfg.s] * 3, cfg.w_bw]
    else:
        tracking = ca.vertcat(pos - ref, vel - v_ref)
        w_track = [cfg.q_p] * 3 + [cfg.q_v] * 3
        y = ca.vertcat(tracking, u - v_ref, du)
        w = [*w_track, *[cfg.r] * 3, *[cfg.s] * 3]
    d_min2 = p[layout.D_MIN2]
    h = [
        ca.sumsqr(pos - p[layout.HEAD + 3 * j : layout.HEAD + 3 * j + 3]) - d_min2
        for j in range(cfg.neighbours)
    ]
    # (6.7e) as two soft rows: the QP stays feasible from any state (a plant that leaves the
    # band, a start outside it), and the penalty makes violating it cost more than any tracking.
    h += [pos[2] - cfg.z_min, cfg.z_max - pos[2]]
    penalty_l1 = [cfg.collision_l1] * cfg.neighbours + [ALTITUDE_PENALTY] * 2
    penalty_l2 = [cfg.collision_l2] * cfg.neighbours + [ALTITUDE_PENALTY] * 2
    v = np.full(3, cfg.v_max)
    return StageOcp(
        x=x,
        u=u,
        p=p,
        x_next=x_next,
        y=y,
        w=np.array(w, dtype=float),
        y_e=tracking,
        w_e=cfg.gamma_e * np.array(w_track, dtype=float),
        h=ca.vertcat(*h),
        z1=np.array(penalty_l1),
        z2=np.array(penalty_l2),
        lbu=-v,
        ubu=v,
        idxbx=(),
        lbx=np.zeros(0),
        ubx=np.zeros(0),
        horizon=cfg.horizon,
    )
