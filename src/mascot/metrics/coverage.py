"""Metrics of a swarm coverage mission: pure functions of a swarm result (any object with the
`SwarmTrace` fields they read, `Flown`).

`swarm_metrics` returns the dictionary written to `metrics.json`: stable snake_case keys with
their unit in the name; a value that is undefined (an RMSE over no sample) is None (JSON null).
All values are deterministic functions of the trace except the wall-clock ones in `TIMING_KEYS`.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import shapely

from mascot.models.camera import swept_footprints

__all__ = [
    "TIMING_KEYS",
    "Flown",
    "covered_region",
    "finite_or_none",
    "min_pairwise_distance",
    "rising_edges",
    "swept_area",
]

TIMING_KEYS = ("solve_ms_median", "solve_ms_p95", "solve_ms_max")


class Flown(Protocol):
    """What these metrics read of a swarm result: time (T+1,) s, positions (T+1, N, 3) m, the
    camera aperture deg, the control period s."""

    time: np.ndarray
    positions: np.ndarray
    aperture_deg: float
    ts_s: float

    @property
    def n_agents(self) -> int: ...


def swept_area(positions: np.ndarray, *, aperture_deg: float) -> shapely.Geometry:
    """Union of the footprints swept between consecutive samples of positions (T, N, 3) m."""
    return shapely.union_all(swept_footprints(positions, aperture_deg=aperture_deg).ravel())


def covered_region(result: Flown) -> shapely.Geometry:
    """Union of all footprints over the mission (exact for the piecewise-linear motion)."""
    return swept_area(result.positions, aperture_deg=result.aperture_deg)


def min_pairwise_distance(result: Flown) -> np.ndarray:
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
