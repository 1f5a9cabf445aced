"""Metrics of a grid-formation mission (thesis ch. 7): pure functions of a `GridResult`.

`grid_metrics` returns the dictionary written to `metrics.json` (keys documented in
docs/scenarios.md). Coverage and circularity are evaluated every `sample_s` (the same 0.1 s as
the ch. 4 missions they are compared with); the gap test runs on every control step.
"""

from __future__ import annotations

import numpy as np
import shapely

from mascot.controllers.bounded_velocity import pursuit_lag
from mascot.metrics.communication import communication_metrics
from mascot.metrics.coverage import finite_or_none, min_pairwise_distance, rising_edges, swept_area
from mascot.metrics.formation import circularity, coverage_gaps, mission_samples
from mascot.systems.grid.result import GridResult

__all__ = ["grid_metrics"]


def grid_metrics(result: GridResult, *, sample_s: float) -> dict[str, object]:
    """Metrics of a ch. 7 mission; rendezvous samples are excluded except where named."""
    k0, ts, aperture = result.mission_start, result.ts_s, result.aperture_deg
    pos = result.positions[k0:]
    _, sampled = mission_samples(result, sample_s)
    covered = swept_area(sampled, aperture_deg=aperture)
    target = result.area_polygon
    disconnected, holes = coverage_gaps(pos, aperture_deg=aperture)
    gap = disconnected | holes
    cp = circularity(sampled, aperture_deg=aperture)
    err = pos[:-1] - result.references[k0:]  # state at sample k vs the reference it was given
    path = shapely.LineString(result.path_xy)
    cross = shapely.distance(shapely.points(pos[:, 0, :2]), path)
    lag = np.linalg.norm(pos[:, 0, :2] - result.path_ref[k0:], axis=1)
    speed = np.abs(result.velocities).max(axis=(0, 1))
    moved = np.linalg.norm(np.diff(result.positions[: k0 + 1, :, :2], axis=0), axis=-1)
    d_min = min_pairwise_distance(result)

    def rms(e: np.ndarray, axis=None) -> float | list[float]:
        value = np.sqrt(np.mean(e**2, axis=axis))
        return value.tolist() if axis is not None else float(value)

    return {
        "n_agents": result.n_agents,
        "cells": result.cells.tolist(),
        "mission_complete": bool(result.mission_complete),
        "mission_time_s": float(len(pos) - 1) * ts,
        "covered_area_m2": float(covered.area),
        "covered_area_in_target_m2": float(covered.intersection(target).area),
        "target_area_m2": float(target.area),
        "circularity_mean": float(cp.mean()),
        "circularity_min": float(cp.min()),
        "detachment_events": rising_edges(gap),
        "detachment_steps": int(gap.sum()),
        "coverage_gap_time_s": float(gap.sum() * ts),
        "disconnected_steps": int(disconnected.sum()),
        "hole_steps": int(holes.sum()),
        "max_speed_mps": {"x": float(speed[0]), "y": float(speed[1]), "z": float(speed[2])},
        "velocity_bound_mps": float(result.m_mps),
        "reference_tracking_rmse_m": {
            "x": rms(err[..., 0]),
            "y": rms(err[..., 1]),
            "z": rms(err[..., 2]),
            "per_agent": rms(np.linalg.norm(err, axis=-1), axis=0),
        },
        "leader_path_error_rmse_m": rms(cross),
        "leader_path_error_max_m": float(cross.max()),
        "leader_carrot_lag_rmse_m": rms(lag),
        "predicted_pursuit_lag_m": pursuit_lag(
            result.path_speed_mps, kp=result.kp, kd=result.kd, m=result.m_mps
        ),
        "gamma_m": float(result.gamma_m),
        "min_distance_m": finite_or_none(d_min[k0:].min()),
        "safety_distance_m": float(2 * result.r_safe_m),
        "rendezvous": None
        if k0 == 0
        else {
            "time_s": float(k0 * ts),
            "total_distance_m": float(moved.sum()),
            "min_distance_m": finite_or_none(d_min[: k0 + 1].min()),
            "converged": bool(result.rendezvous_converged),
        },
        **communication_metrics(result),
    }
