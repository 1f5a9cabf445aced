"""Metrics of a leader-follower mission (ch. 4; ch. 5 adds its own): the dictionary written to
`metrics.json`, a pure function of the `LeaderFollowerResult` (keys documented in
docs/scenarios.md)."""

from __future__ import annotations

import numpy as np

from mascot.metrics.communication import communication_metrics
from mascot.metrics.coverage import (
    covered_region,
    finite_or_none,
    min_pairwise_distance,
    rising_edges,
)
from mascot.metrics.formation import circularity, coverage_gaps, detachment_ratios
from mascot.swarm.leader_follower.result import LeaderFollowerResult

__all__ = ["efficiency", "leader_follower_metrics"]


def efficiency(result: LeaderFollowerResult) -> float:
    """Efficiency index eta = 1 - T_S / T_tot, Eq. (4.20)."""
    t_tot = result.time[-1]
    return float(1.0 - result.recovery.sum() * result.ts_s / t_tot) if t_tot > 0 else 1.0


def leader_follower_metrics(
    result: LeaderFollowerResult, *, transient_s: float, risk_overlap: float
) -> dict:
    """Metrics of a leader-follower mission (see docs/scenarios.md for each key's meaning);
    `risk_overlap` is the overlap below which a pair is at risk of detachment (Sec. 4.3, the
    scenario's `recovery.enter_overlap`)."""
    covered = covered_region(result)
    area = result.area_polygon
    err = result.positions[:, :, 2] - result.z_ref
    after = result.time >= transient_s
    tan_half = np.tan(np.deg2rad(result.aperture_deg) / 2)
    ratios = detachment_ratios(result.positions, result.actuation_edges, tan_half)
    detached = (ratios >= 1.0).any(axis=1) if ratios.size else np.zeros(len(result.time), bool)
    at_risk = ratios >= 1.0 - risk_overlap  # (T+1, E): overlap = 1 - rho, Eq. (4.15)
    leader_err = np.linalg.norm(result.positions[:, 0, :2] - result.path_ref, axis=1)
    speeds = np.abs(result.inputs)
    cp = circularity(result.positions, aperture_deg=result.aperture_deg)
    disconnected, holes = coverage_gaps(result.positions, aperture_deg=result.aperture_deg)
    solve = result.solve_ms.ravel()

    def rmse(e: np.ndarray) -> list[float] | None:  # None (JSON null) when there is no sample
        return np.sqrt(np.mean(e**2, axis=0)).tolist() if len(e) else None

    return {
        "n_agents": result.n_agents,
        "mission_complete": bool(result.mission_complete),
        "mission_time_s": float(result.time[-1]),
        "covered_area_m2": float(covered.area),
        "covered_area_in_target_m2": float(covered.intersection(area).area),
        "target_area_m2": float(area.area),
        "efficiency_eta": efficiency(result),
        "time_in_recovery_s": float(result.recovery.sum() * result.ts_s),
        "recovery_entries": rising_edges(result.recovery),
        "detachment_events": rising_edges(detached),
        # Sec. 5.7's "potential detachment events": a pair's overlap falling below the risk
        # threshold, pair by pair (every detachment is one; the recovery state usually stops
        # the pair before its footprints part).
        "detachment_risk_events": sum(rising_edges(at_risk[:, e]) for e in range(ratios.shape[1]))
        if ratios.size
        else 0,
        "circularity_mean": float(cp.mean()),
        "circularity_min": float(cp.min()),
        "coverage_gap_time_s": float(np.sum(disconnected | holes) * result.ts_s),
        "altitude_rmse_m": {
            "per_agent": rmse(err),
            "overall": float(np.sqrt(np.mean(err**2))),
        },
        "altitude_rmse_after_transient_m": {
            "transient_s": float(transient_s),
            "per_agent": rmse(err[after]),
            "overall": float(np.sqrt(np.mean(err[after] ** 2))) if after.any() else None,
        },
        "leader_path_error_rmse_m": float(np.sqrt(np.mean(leader_err**2))),
        "min_distance_m": finite_or_none(min_pairwise_distance(result).min()),
        "safety_distance_m": float(2 * result.r_safe_m),
        "max_abs_input_mps": {
            "leader_xy": float(speeds[:, 0, :2].max()) if len(speeds) else 0.0,
            "followers_xy": float(speeds[:, 1:, :2].max()) if len(speeds) else 0.0,
            "z": float(speeds[:, :, 2].max()) if len(speeds) else 0.0,
        },
        "safety_filter_active_fraction": float(result.safety_active.mean())
        if result.safety_active.size
        else 0.0,
        # The filter's guarantee (4.5) assumes every state exact: decisions taken on an
        # estimated one (a state lost or late) are where it lapses.
        "stale_state_decisions": int(np.count_nonzero(result.stale_states)),
        "safety_filter_exact_states": not np.any(result.stale_states),
        "solver_failures": int(result.solver_failed.sum()),
        "solver_calls": int(result.solver_failed.size),
        "solve_ms_median": float(np.median(solve)) if solve.size else None,
        "solve_ms_p95": float(np.percentile(solve, 95)) if solve.size else None,
        "solve_ms_max": float(solve.max()) if solve.size else None,
        **communication_metrics(result),
    }
