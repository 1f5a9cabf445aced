"""Result container of a grid-formation mission (thesis ch. 7) and its `trace.npz` form.

Axis convention `(time, agent, dim)` as in `SwarmResult`; sample k is time k * ts_s. States have
T + 1 samples, inputs and references T (the reference of step k is computed from the state at
sample k). Agent a sits in grid cell `cells[a]`; agent 0 is the leader at (0, 0). Samples before
`mission_start` are the rendezvous (none when the swarm starts in its grid).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mascot.simulation.results import SwarmTrace

__all__ = ["GridResult"]


@dataclass(frozen=True)
class GridResult(SwarmTrace):
    """Everything a grid mission produced, SI units.

    Attributes
    ----------
    time : (T+1,) s
    positions : (T+1, N, 3) m
    velocities : (T+1, N, 3) m/s
    inputs : (T, N, 3) m/s^2, accelerations of Eq. (7.27) held over [t_k, t_k+1)
    references : (T, N, 3) m, (x^r, y^r, z^r): Eqs. (7.3)-(7.26) and (4.19)
    bandwidth : (T+1, N) kbit/s measured by each agent at its position
    path_ref : (T+1, 2) m, the leader's reference point on the path (its start in rendezvous)
    cells : (N, 2) int, (row, col) of each agent
    path_xy : (M, 2) m, the path sampled densely (for plots)
    area_bounds : (4,) m, (xmin, ymin, xmax, ymax) of the target area
    bandwidth_grid : (ny, nx) kbit/s at the grid nodes (for plots)
    rendezvous_start : (N, 2) m, where the agents started (equal to the grid when none)
    messages_sent, bytes_sent : (N,) int, what each agent sent over the run
    exchange_rounds : (T,) int, exchange rounds the executor ran in each step
    ts_s : control period, s
    aperture_deg : camera aperture phi, deg
    r_safe_m : safety radius, m (agents must stay 2 r_safe apart)
    m_mps : velocity bound M of (7.27), m/s
    kp, kd : gains K_p 1/s^2, K_d 1/s of (7.27)
    path_speed_mps : speed of the leader's carrot along the path, m/s
    gamma_m : overlap parameter gamma, m
    mission_start : index of the first mission sample (rendezvous samples come before it)
    rendezvous_converged : every agent reached its cell (True when there was no rendezvous)
    mission_complete : the leader reached the path's end before simulation.max_time_s
    """

    time: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    inputs: np.ndarray
    references: np.ndarray
    bandwidth: np.ndarray
    path_ref: np.ndarray
    cells: np.ndarray
    path_xy: np.ndarray
    area_bounds: np.ndarray
    bandwidth_grid: np.ndarray
    rendezvous_start: np.ndarray
    messages_sent: np.ndarray
    bytes_sent: np.ndarray
    exchange_rounds: np.ndarray
    ts_s: float
    aperture_deg: float
    r_safe_m: float
    m_mps: float
    kp: float
    kd: float
    path_speed_mps: float
    gamma_m: float
    mission_start: int
    rendezvous_converged: bool
    mission_complete: bool

    def mission(self, every: int = 1) -> slice:
        """Slice of the state samples of the mission proper, every `every`-th sample."""
        return slice(self.mission_start, None, every)
