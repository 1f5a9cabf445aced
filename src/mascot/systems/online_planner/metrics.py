"""Metrics of a ch. 5 mission: the leader-follower metrics and what coverage adds (Sec. 5.4,
5.7), a pure function of the `CoverageResult` (keys documented in docs/scenarios.md).

Coverage is recounted from the flown trace on a raster of its own (`CoverageGrid`, the
footprints at every sample), independent of what the leader's planner believed.
"""

from __future__ import annotations

import numpy as np
import shapely

from mascot.metrics.coverage import rising_edges
from mascot.metrics.coverage_grid import CoverageGrid
from mascot.swarm.leader_follower.metrics import leader_follower_metrics
from mascot.systems.online_planner.result import CoverageResult

__all__ = [
    "ABOVE_TOLERANCE_M",
    "coverage_grid",
    "coverage_metrics",
    "ground_sample_distance_cm",
    "outside_area",
]

# An agent "flies above the altitude its bandwidth supports" when z > z_ref(b) + this: half a
# metre is a 5-8 % larger footprint (and bit rate per pixel) at the ch. 5 altitudes of 6-15 m.
# The same half metre is the altitude error from which an agent should be climbing or
# descending toward its reference (Fig. 5.6.3).
ABOVE_TOLERANCE_M = 0.5


def coverage_grid(result: CoverageResult, *, cell_m: float) -> CoverageGrid:
    """The raster of every footprint of the flown trace, stamped by sample."""
    grid = CoverageGrid(result.area_polygon, cell_m=cell_m)
    half = result.half_sides
    for k in range(len(result.time)):
        grid.add_squares(k, result.positions[k, :, :2], half[k])
    return grid


def _swath(result: CoverageResult) -> dict[str, float | None]:
    """Mean height of the union shape (m) while the leader is in the high- / low-bandwidth
    half of the range, and in the upper / lower half of the area (Sec. 5.6.3)."""
    half = result.half_sides
    y = result.positions[:, :, 1]
    height = np.max(y + half, axis=1) - np.min(y - half, axis=1)
    b = result.bandwidth[:, 0]
    b_mid = 0.5 * (b.min() + b.max()) if len(b) else 0.0
    ymin, ymax = result.area_bounds[1], result.area_bounds[3]
    upper = result.positions[:, 0, 1] >= 0.5 * (ymin + ymax)

    def mean(mask: np.ndarray) -> float | None:
        return float(height[mask].mean()) if mask.any() else None

    return {
        "high_bandwidth": mean(b > b_mid),
        "low_bandwidth": mean(b <= b_mid),
        "upper_half": mean(upper),
        "lower_half": mean(~upper),
    }


def outside_area(result: CoverageResult) -> dict[str, float]:
    """Where the swarm flew beyond the area: the fraction of samples with the leader outside
    it (its boundary counts as inside), the share of the footprint area flown (every agent,
    every sample; overlaps counted each time) that lies outside it, and how far the leader
    went below the area's lowest point, m (0 if never)."""
    area = result.area_polygon
    xy, half = result.positions[:, :, :2], result.half_sides
    leader_out = ~shapely.intersects_xy(area, xy[:, 0, 0], xy[:, 0, 1])
    boxes = shapely.box(*(xy - half[..., None]).T.reshape(2, -1),
                        *(xy + half[..., None]).T.reshape(2, -1))  # fmt: skip
    total = float(shapely.area(boxes).sum())
    inside = float(shapely.area(shapely.intersection(boxes, area)).sum())
    below = result.area_bounds[1] - float(xy[:, 0, 1].min())
    return {
        "leader_outside_area_fraction": float(leader_out.mean()),
        "footprint_outside_area_fraction": 1.0 - inside / total if total > 0 else 0.0,
        "leader_below_area_m": max(0.0, below),
    }


def ground_sample_distance_cm(result: CoverageResult, image_width_px: int) -> dict[str, float]:
    """The ground sample distance, cm per pixel, Eq. (3.1): sensor width x altitude / (focal
    length x image width) = 2 z tan(phi / 2) / W, the footprint's side over the frame's pixels
    (a proxy for the detail the video can show, before compression). Its mean and maximum over
    every agent and sample."""
    gsd = 100.0 * 2.0 * result.half_sides / image_width_px
    return {"mean": float(gsd.mean()), "max": float(gsd.max())}


def coverage_metrics(
    result: CoverageResult,
    *,
    transient_s: float,
    risk_overlap: float,
    cell_m: float,
    image_width_px: int,
) -> dict[str, object]:
    """Metrics of a ch. 5 mission (docs/scenarios.md gives each key's meaning): those of
    `leader_follower_metrics` (`transient_s`, `risk_overlap`), coverage on a raster of `cell_m`,
    the ground sample distance of a frame `image_width_px` wide."""
    grid = coverage_grid(result, cell_m=cell_m)
    n_holes, hole_area = grid.holes()
    series = grid.coverage_series(len(result.time))
    every = max(1, int(round(1.0 / result.ts_s)))  # the series at 1 Hz
    steps = np.linalg.norm(np.diff(result.positions, axis=0), axis=2)
    above = result.positions[:, :, 2] > result.z_ref + ABOVE_TOLERANCE_M
    gap = (result.z_ref - result.positions[:, :, 2])[:-1]  # at the sample each input starts
    far = np.abs(gap) > ABOVE_TOLERANCE_M
    toward = np.sign(result.inputs[:, :, 2]) == np.sign(gap)
    return {
        **leader_follower_metrics(result, transient_s=transient_s, risk_overlap=risk_overlap),
        "coverage_pct": 100.0 * grid.coverage_fraction,
        "coverage_series": {
            "time_s": result.time[::every].tolist(),
            "coverage_pct": (100.0 * series[::every]).tolist(),
        },
        "uncovered_spots": {"count": n_holes, "area_m2": hole_area},
        "path_length_m": {"per_agent": steps.sum(axis=0).tolist(), "total": float(steps.sum())},
        "control_effort": float(np.sum(result.inputs**2)),
        "turns": rising_edges(result.turning),
        "swath_width_m": _swath(result),
        "above_supported_altitude_fraction": above.mean(axis=0).tolist(),
        "altitude_toward_reference_fraction": float(toward[far].mean()) if far.any() else None,
        "ground_sample_distance_cm": ground_sample_distance_cm(result, image_width_px),
        **outside_area(result),
    }
