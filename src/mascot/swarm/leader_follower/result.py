"""Result container of a leader-follower NMPC mission (ch. 4, and ch. 5 as its base), saved as
`trace.npz`, and how it is built from the executor's trace."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from mascot.runtime.executor import ExecutorTrace
from mascot.swarm.altitude import AltitudeMap
from mascot.swarm.trace import SwarmTrace

__all__ = ["LeaderFollowerResult", "leader_follower_result"]


@dataclass(frozen=True)
class LeaderFollowerResult(SwarmTrace):
    """A leader-follower mission (`SwarmTrace` and what its NMPC agents add).

    Attributes
    ----------
    z_ref : (T+1, N) m, reference altitude from the measured bandwidth, Eq. (4.19)
    recovery : (T,) bool, swarm in the recovery state during step k (Sec. 4.3)
    solve_ms : (T, N) ms, wall time of each agent's NMPC solve (not deterministic)
    solver_failed : (T, N) bool, solve failed and the agent fell back (shifted plan, braking)
    safety_active : (T, N) bool, the safety filter changed the agent's command at step k
    actuation_edges : (E, 2) int, the actuation graph's edges (Fig. 4.4.1)
    stale_states : (T, N) int, other agents whose state the agent's safety filter had to
        estimate at step k (not heard that step; empty in a trace written before it existed)
    """

    z_ref: np.ndarray
    recovery: np.ndarray
    solve_ms: np.ndarray
    solver_failed: np.ndarray
    safety_active: np.ndarray
    actuation_edges: np.ndarray
    stale_states: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), int), kw_only=True)

    HEADLINE_METRICS: ClassVar[tuple[str, ...]] = (
        "covered_area_m2",
        "covered_area_in_target_m2",
        "circularity_mean",
        "circularity_min",
        "coverage_gap_time_s",
        "mission_time_s",
        "min_distance_m",
    )

    def phase(self, k: int) -> str:
        """'recovery' or 'tracking' at sample k (Sec. 4.3; the last sample keeps the state of
        the last step)."""
        step = min(k, len(self.recovery) - 1)
        return "recovery" if step >= 0 and self.recovery[step] else "tracking"


def leader_follower_result(
    cls: type[LeaderFollowerResult],
    trace: ExecutorTrace,
    *,
    field,
    altitude: AltitudeMap,
    area_vertices: np.ndarray,
    actuation_edges: np.ndarray,
    aperture_deg: float,
    r_safe_m: float,
    ts_s: float,
    path_ref: np.ndarray,
    path_xy: np.ndarray,
    **extra,
) -> LeaderFollowerResult:
    """The result (`cls`, with the system's `extra` fields) of a leader-follower mission's
    trace: the states are positions (single integrators, (4.1)); what each agent measured is
    the field at its recorded position."""
    n, t_count = trace.states.shape[1], len(trace.states)
    bandwidth = field(trace.states[..., 0], trace.states[..., 1])
    empty = np.zeros((0, n))
    info = {k: trace.info.get(k, empty) for k in ("recovery", "solve_ms")}
    info |= {k: trace.info.get(k, empty).astype(bool) for k in ("solver_failed", "safety_active")}
    return cls(
        time=ts_s * np.arange(t_count),
        positions=trace.states,
        inputs=trace.commands,
        z_ref=altitude.over(bandwidth),
        bandwidth=bandwidth,
        recovery=info["recovery"][:, 0].astype(bool),
        solve_ms=info["solve_ms"],
        solver_failed=info["solver_failed"],
        safety_active=info["safety_active"],
        stale_states=trace.info.get("stale_states", empty).astype(int),
        area_vertices=np.array(area_vertices, dtype=float),
        bandwidth_grid=field.values,
        bandwidth_cell_m=float(field.cell_m),
        actuation_edges=np.asarray(actuation_edges, dtype=int).reshape(-1, 2),
        messages_sent=trace.messages_sent,
        bytes_sent=trace.bytes_sent,
        messages_lost=trace.messages_lost,
        exchange_rounds=trace.rounds,
        ts_s=ts_s,
        aperture_deg=aperture_deg,
        r_safe_m=r_safe_m,
        mission_complete=trace.stopped,
        path_ref=path_ref,
        path_xy=path_xy,
        **extra,
    )
