"""Result container of an event-triggered DMPC mission (thesis ch. 6) and its `trace.npz` form.

Axis convention `(time, agent, dim)`; sample k is time k * ts_s. States have T + 1 samples,
per-step agent data (broadcasts, deviations, solve times) T. Agent 0 is the leader.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from mascot.runtime.trace import LegacyFields, NpzTrace

__all__ = ["EtDmpcResult"]


def _rectangle(width_height: np.ndarray) -> np.ndarray:
    """(4, 2) m, the corners of [0, width] x [0, height], counter-clockwise."""
    w, h = np.asarray(width_height, dtype=float)
    return np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])


@dataclass(frozen=True)
class EtDmpcResult(NpzTrace):
    """One ch. 6 mission.

    Attributes
    ----------
    time : (T+1,) s
    positions, velocities : (T+1, N, 3) m, m/s
    inputs : (T, N, 3) m/s, the velocity commands u_i(k) (`commands` in a trace written before
        the name was shared with every swarm)
    reference : (T+1, 3) m, the leader's reference p-bar(t)
    desired : (T+1, N, 3) m, p_1 + delta_i from the true leader (row 0: the reference), (6.5)
    bandwidth : (T, N) measured b_i; z_bw : (T, N) m, H(b_i) of (4.19)
    broadcast : (T, N) bool, agent i broadcast its plan at step k
    deviation : (T, N) e_i(k) of (6.15) (inf before a first broadcast)
    solve_ms, trigger_ms : (T, N) ms, NMPC solve and trigger evaluation, per agent and step
    solver_failed : (T, N) bool, the solve failed and the shifted previous plan was applied
    neighbours : (T, N) int, agents planned around
    slack_max : (T, N) the largest collision slack of the solve, m^2
    messages_sent, bytes_sent : (N,) over the run; messages_lost : (N,) copies lost on the way
        to i (`lost` in an older trace)
    exchange_rounds : (T,) rounds per step (2 at the first step: the announcement; then 1)
    area_vertices : (V, 2) m, the target area's polygon, counter-clockwise (not closed); a
        trace written before it has `area` (2,), width and height, read as the rectangle
    d_safe_m, d_min_m : (6.17), m; epsilon; protocol
    wall_time_s : wall-clock time of the run (all agents, one process), s
    """

    time: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    inputs: np.ndarray
    reference: np.ndarray
    desired: np.ndarray
    bandwidth: np.ndarray
    z_bw: np.ndarray
    broadcast: np.ndarray
    deviation: np.ndarray
    solve_ms: np.ndarray
    trigger_ms: np.ndarray
    solver_failed: np.ndarray
    neighbours: np.ndarray
    slack_max: np.ndarray
    messages_sent: np.ndarray
    bytes_sent: np.ndarray
    messages_lost: np.ndarray
    exchange_rounds: np.ndarray
    area_vertices: np.ndarray
    ts_s: float
    d_safe_m: float
    d_min_m: float
    epsilon: float
    protocol: str
    wall_time_s: float = 0.0

    LEGACY_FIELDS: ClassVar[LegacyFields] = {
        "area_vertices": ("area", _rectangle),
        "inputs": ("commands", np.asarray),
        "messages_lost": ("lost", np.asarray),
    }

    @property
    def n_agents(self) -> int:
        return int(self.positions.shape[1])

    @property
    def steps(self) -> int:
        return int(self.broadcast.shape[0])
