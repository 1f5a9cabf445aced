"""Metrics of a ch. 6 mission (Sec. 6.6.4): the dictionary written to `metrics.json`, a pure
function of the `EtDmpcResult` (keys documented in docs/scenarios.md)."""

from __future__ import annotations

import numpy as np

from mascot.metrics.communication import communication_metrics
from mascot.systems.et_dmpc.result import EtDmpcResult

__all__ = [
    "IN_FLIGHT_S",
    "comm_rate",
    "et_dmpc_metrics",
    "formation_rmse",
    "min_distance_over_time",
]

# The start transient: drones drawn within +-1 m of their slots (Sec. 6.6.3) settle into the
# formation within it; the "in flight" metrics count the samples from here on.
IN_FLIGHT_S = 5.0


def comm_rate(result: EtDmpcResult) -> float:
    """rho: broadcasts over the possible ones (every agent at every step), Sec. 6.6.4."""
    return float(result.broadcast.mean())


def formation_rmse(result: EtDmpcResult, from_s: float = 0.0) -> float | None:
    """RMSE of the followers' planar positions from p_1 + delta_i over the samples after the
    initial one and from `from_s` on (None if there are none), m (Sec. 6.6.4; planar as (6.5)
    states the formation)."""
    keep = (result.time > 0) & (result.time >= from_s - 1e-9)
    if not keep.any():
        return None
    err = result.positions[keep, 1:, :2] - result.desired[keep, 1:, :2]
    return float(np.sqrt(np.mean(np.sum(err**2, axis=-1))))


def min_distance_over_time(result: EtDmpcResult) -> np.ndarray:
    """min over pairs of ||p_i - p_j|| at each sample, (T+1,) m."""
    p = result.positions
    i, j = np.triu_indices(result.n_agents, 1)
    return np.linalg.norm(p[:, i] - p[:, j], axis=-1).min(axis=1)


def _per_second_min(d: np.ndarray, ts: float) -> list[float]:
    """The minimum of each second of the series (the last second may be shorter), for plots
    of every run of a study (Fig. 6.6.7) without their traces."""
    per = max(1, int(round(1.0 / ts)))
    return [float(d[i : i + per].min()) for i in range(0, len(d), per)]


def et_dmpc_metrics(result: EtDmpcResult) -> dict[str, object]:
    """Metrics of one mission (see docs/scenarios.md for each key)."""
    d = min_distance_over_time(result)
    in_flight = result.time >= IN_FLIGHT_S - 1e-9
    leader_err = result.positions[1:, 0, :2] - result.reference[1:, :2]
    solve = result.solve_ms.ravel()
    trig = result.trigger_ms.ravel()
    broadcasts = result.broadcast.sum(axis=0)
    return {
        "n_agents": result.n_agents,
        "steps": result.steps,
        "mission_time_s": float(result.time[-1]),
        "protocol": result.protocol,
        "epsilon": float(result.epsilon),
        "comm_rate_rho": comm_rate(result),
        "broadcasts": {"per_agent": broadcasts.tolist(), "total": int(broadcasts.sum())},
        "trigger_rate_per_agent": (broadcasts / max(result.steps, 1)).tolist(),
        "formation_rmse_m": formation_rmse(result),
        "formation_rmse_in_flight_m": formation_rmse(result, IN_FLIGHT_S),
        # planar: the leader follows its path in 2D (Sec. 6.3), its altitude is H(b)'s or
        # the path's, per cost
        "leader_tracking_rmse_m": float(np.sqrt(np.mean(np.sum(leader_err**2, -1)))),
        "min_distance_m": float(d.min()),
        "min_distance_in_flight_m": float(d[in_flight].min()) if in_flight.any() else None,
        "in_flight_from_s": IN_FLIGHT_S,
        "min_distance_per_second_m": _per_second_min(d, result.ts_s),
        "safety_distance_m": float(result.d_safe_m),
        "safety_margin_m": float(d.min() - result.d_safe_m),
        "inflated_distance_m": float(result.d_min_m),
        "max_abs_command_mps": float(np.abs(result.inputs).max()),
        "altitude_range_m": [
            float(result.positions[..., 2].min()),
            float(result.positions[..., 2].max()),
        ],  # fmt: skip
        "solver_failures": int(result.solver_failed.sum()),
        "solver_calls": int(result.solver_failed.size),
        "solve_ms_median": float(np.median(solve)),
        "solve_ms_p95": float(np.percentile(solve, 95)),
        "solve_ms_max": float(solve.max()),
        "trigger_ms_median": float(np.median(trig)),
        "trigger_ms_max": float(trig.max()),
        "wall_time_s": float(result.wall_time_s),
        "real_time_factor": float(result.wall_time_s / result.time[-1]),
        **communication_metrics(result),
    }
