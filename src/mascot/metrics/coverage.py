"""Metrics of a swarm coverage mission: pure functions of a `SwarmResult`.

`swarm_metrics` returns the dictionary written to `metrics.json`: stable snake_case keys with
their unit in the name; a value that is undefined (an RMSE over no sample) is None (JSON null).
All values are deterministic functions of the trace except the wall-clock ones in `TIMING_KEYS`.
"""

from __future__ import annotations

import numpy as np
import shapely

from mascot.metrics.communication import communication_metrics
from mascot.metrics.formation import circularity, coverage_gaps, detachment_ratios
from mascot.models.camera import swept_footprints
from mascot.simulation.results import SwarmResult

__all__ = [
    "TIMING_KEYS",
    "covered_region",
    "efficiency",
    "finite_or_none",
    "min_pairwise_distance",
    "rising_edges",
    "swarm_metrics",
    "swept_area",
]

TIMING_KEYS = ("solve_ms_median", "solve_ms_p95", "solve_ms_max")


def swept_area(positions: np.ndarray, *, aperture_deg: float) -> shapely.Geometry:
    """Union of the footprints swept between consecutive samples of positions (T, N, 3) m."""
    return shapely.union_all(swept_footprints(positions, aperture_deg=aperture_deg).ravel())


def covered_region(result: SwarmResult) -> shapely.Geometry:
    """Union of all footprints over the mission (exact for the piecewise-linear motion)."""
    return swept_area(result.positions, aperture_deg=result.aperture_deg)


def efficiency(result: SwarmResult) -> float:
    """Efficiency index eta = 1 - T_S / T_tot, Eq. (4.20)."""
    t_tot = result.time[-1]
    return float(1.0 - result.recovery.sum() * result.ts_s / t_tot) if t_tot > 0 else 1.0


def min_pairwise_distance(result: SwarmResult) -> np.ndarray:
    """(T+1,) m, smallest planar distance between any two agents at each sample (as in (4.5));
    inf for a single agent."""
    if result.n_agents < 2:
        return np.full(len(result.positions), np.inf)
    xy = result.positions[:, :, :2]
    d = np.linalg.norm(xy[:, :, None, :] - xy[:, None, :, :], axis=-1)
    iu = np.triu_indices(result.n_agents, 1)
    return d[:, iu[0], iu[1]].min(axis=1)


def finite_or_none(x: float) -> float | None:
    """x as a float, or None (JSON null) when it is not finite (e.g. no pair of agents)."""
    return float(x) if np.isfinite(x) else None


def rising_edges(flags: np.ndarray) -> int:
    """Number of runs of True (episodes) in a boolean time series."""
    f = np.concatenate([[False], np.asarray(flags, dtype=bool)])
    return int(np.sum(f[1:] & ~f[:-1]))


def swarm_metrics(result: SwarmResult, *, transient_s: float) -> dict[str, object]:
    """Metrics of a ch. 4 mission (see docs/scenarios.md for the meaning of each key)."""
    covered = covered_region(result)
    xmin, ymin, xmax, ymax = result.area_bounds
    area = shapely.box(xmin, ymin, xmax, ymax)
    err = result.positions[:, :, 2] - result.z_ref
    after = result.time >= transient_s
    tan_half = np.tan(np.deg2rad(result.aperture_deg) / 2)
    ratios = detachment_ratios(result.positions, result.actuation_edges, tan_half)
    detached = (ratios >= 1.0).any(axis=1) if ratios.size else np.zeros(len(result.time), bool)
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
        "solver_failures": int(result.solver_failed.sum()),
        "solver_calls": int(result.solver_failed.size),
        "solve_ms_median": float(np.median(solve)) if solve.size else None,
        "solve_ms_p95": float(np.percentile(solve, 95)) if solve.size else None,
        "solve_ms_max": float(solve.max()) if solve.size else None,
        **communication_metrics(result),
    }
