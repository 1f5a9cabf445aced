"""Result container of a ch. 4 mission (saved as `trace.npz` by `runtime.trace.NpzTrace`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mascot.runtime.trace import SwarmTrace

__all__ = ["SwarmResult"]


@dataclass(frozen=True)
class SwarmResult(SwarmTrace):
    """A ch. 4 mission (`SwarmTrace` and what its NMPC agents add).

    Attributes
    ----------
    z_ref : (T+1, N) m, reference altitude from the measured bandwidth, Eq. (4.19)
    recovery : (T,) bool, swarm in the recovery state during step k (Sec. 4.3)
    solve_ms : (T, N) ms, wall time of each agent's NMPC solve (not deterministic)
    solver_failed : (T, N) bool, solve failed and the shifted previous plan was applied
    safety_active : (T, N) bool, the safety filter changed the agent's command at step k
    actuation_edges : (E, 2) int, the actuation graph's edges (Fig. 4.4.1)
    """

    z_ref: np.ndarray
    recovery: np.ndarray
    solve_ms: np.ndarray
    solver_failed: np.ndarray
    safety_active: np.ndarray
    actuation_edges: np.ndarray
