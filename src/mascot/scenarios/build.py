"""What the swarm systems wire alike from their scenario: the path, the area, the bandwidth
field, and the geometric checks on them (each raises `ConfigError` naming the key).
"""

from __future__ import annotations

import numpy as np

from mascot.environment.bandwidth import BandwidthField
from mascot.errors import ConfigError
from mascot.planners.paths import ArcLengthPath, road_path, semicircle_path, sine_path
from mascot.scenarios.schema import RoadPath, SemicirclePath, SinePath

__all__ = [
    "area_bounds",
    "build_field",
    "build_path",
    "check_path",
    "check_start_separation",
    "inside_area",
]


def build_path(cfg: SinePath | SemicirclePath | RoadPath) -> ArcLengthPath:
    if isinstance(cfg, SinePath):
        return sine_path(
            x_start=cfg.x_start_m,
            x_end=cfg.x_end_m,
            y_center=cfg.y_center_m,
            amplitude=cfg.amplitude_m,
            periods=cfg.periods,
        )
    if isinstance(cfg, SemicirclePath):
        return semicircle_path(
            center_x=cfg.center_x_m, center_y=cfg.center_y_m, radius=cfg.radius_m
        )
    return road_path(waypoints=np.array(cfg.waypoints_m), corner_radius=cfg.corner_radius_m)


def area_bounds(sc) -> tuple[float, float, float, float]:
    """(xmin, ymin, xmax, ymax) m of a swarm scenario's target area."""
    return (0.0, 0.0, sc.area.width_m, sc.area.height_m)


def build_field(sc) -> BandwidthField:
    """The bandwidth field of a swarm scenario: drawn from `seed` alone, so scenarios of any
    strategy with the same seed, area and bandwidth keys fly over the same field."""
    return BandwidthField.uniform_random(
        area_bounds(sc),
        cell_m=sc.bandwidth.cell_m,
        b_min=sc.bandwidth.min_kbps,
        b_max=sc.bandwidth.max_kbps,
        rng=np.random.default_rng(sc.seed),
        interpolation=sc.bandwidth.interpolation,
    )


def inside_area(xy: np.ndarray, bounds: tuple[float, float, float, float]) -> np.ndarray:
    xmin, ymin, xmax, ymax = bounds
    return (xy[:, 0] >= xmin) & (xy[:, 0] <= xmax) & (xy[:, 1] >= ymin) & (xy[:, 1] <= ymax)


def check_path(sc) -> ArcLengthPath:
    """The scenario's path, after checking it lies inside the area."""
    path = build_path(sc.path)
    outside = ~inside_area(path.xy, area_bounds(sc))
    if outside.any():
        x, y = path.xy[np.argmax(outside)]
        raise ConfigError(
            f"path: leaves the area [0, {sc.area.width_m}] x [0, {sc.area.height_m}] m "
            f"(at x={x:.1f}, y={y:.1f}); move the path or enlarge area.width_m/area.height_m"
        )
    return path


def check_start_separation(pos0: np.ndarray, safety_m: float, key: str, remedy: str) -> None:
    """ConfigError naming `key` if two agents would start closer than the safety distance."""
    xy = pos0[:, :2]
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1) + np.diag(np.full(len(xy), np.inf))
    if d.min() < safety_m:
        raise ConfigError(
            f"{key}: two agents would start {d.min():.2f} m apart, closer than the safety "
            f"distance {safety_m:g} m (2 R_safe, Eq. (4.5)); {remedy}"
        )
