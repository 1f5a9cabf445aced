"""What the swarm systems wire alike from their scenario: the path, the area, the bandwidth
field, the altitude map, the channel and the plant, and the geometric checks on them (each
raises `ConfigError` naming the key).
"""

from __future__ import annotations

import numpy as np
import shapely

from mascot.controllers.low_level import LowLevelGains
from mascot.environment.bandwidth import BandwidthField, HotspotField, SampledField, StepField
from mascot.errors import ConfigError
from mascot.models.quadrotor import QuadrotorParams
from mascot.planners.paths import ArcLengthPath, road_path, semicircle_path, sine_path
from mascot.runtime.plant import CommandDelay, Dynamics, ModelPlant, Plant
from mascot.runtime.quadrotor import QuadrotorPlant
from mascot.runtime.transport import IdealTransport, LossyTransport, Transport
from mascot.swarm.altitude import AltitudeMap
from mascot.swarm.schema import (
    CommConfig,
    PlantConfig,
    RoadPath,
    SemicirclePath,
    SensorsConfig,
    SinePath,
)
from mascot.swarm.sensing import BandwidthSensors

__all__ = [
    "altitude_map",
    "area_bounds",
    "area_polygon",
    "build_field",
    "build_path",
    "build_plant",
    "build_sensors",
    "build_transport",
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
    return sc.area.bounds


def area_polygon(sc) -> shapely.Polygon:
    """The target area of a swarm scenario, m (counter-clockwise)."""
    return sc.area.polygon


def build_field(sc) -> BandwidthField | SampledField:
    """The bandwidth field (kbit/s) of a swarm scenario, by `bandwidth.kind` over the area's
    bounding box: `uniform` is drawn from `seed` alone (Sec. 4.6), so scenarios of any strategy
    with the same seed, area and bandwidth keys fly over the same field; `diagonal`,
    `horizontal` (Sec. 5.6.3) and `hotspots` (Eq. (6.6)) are exact functions, sampled on nodes
    `cell_m` apart only for the plots."""
    b, bounds = sc.bandwidth, area_bounds(sc)
    if b.kind == "uniform":
        return BandwidthField.uniform_random(
            bounds,
            cell_m=b.cell_m,
            b_min=b.min_kbps,
            b_max=b.max_kbps,
            rng=np.random.default_rng(sc.seed),
            interpolation=b.interpolation,
        )
    if b.kind == "hotspots":
        function = HotspotField(
            base=b.min_kbps,
            centres=np.array([(h.x_m, h.y_m) for h in b.hotspots], dtype=float).reshape(-1, 2),
            peaks=np.array([h.peak_kbps for h in b.hotspots], dtype=float),
            sigmas=np.array([h.sigma_m for h in b.hotspots], dtype=float),
        )
    else:
        step = StepField.diagonal if b.kind == "diagonal" else StepField.horizontal
        function = step(bounds, low=b.min_kbps, high=b.max_kbps, transition_m=b.transition_m)
    return SampledField.over(function, bounds, b.cell_m)


def inside_area(xy: np.ndarray, area: shapely.Polygon) -> np.ndarray:
    """(P,) bool: each point of `xy` ((P, 2) m) lies in the area or on its boundary."""
    return shapely.intersects_xy(area, xy[:, 0], xy[:, 1])


def check_path(sc) -> ArcLengthPath:
    """The scenario's path, after checking it lies inside the area."""
    path = build_path(sc.path)
    outside = ~inside_area(path.xy, area_polygon(sc))
    if outside.any():
        x, y = path.xy[np.argmax(outside)]
        a = sc.area
        area, remedy = (
            (f"[0, {a.width_m}] x [0, {a.height_m}] m", "enlarge area.width_m/area.height_m")
            if a.vertices is None
            else ("given by area.vertices", "change area.vertices")
        )
        raise ConfigError(
            f"path: leaves the area {area} (at x={x:.1f}, y={y:.1f}); move the path or {remedy}"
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


def altitude_map(sc) -> AltitudeMap:
    """H(b) of a swarm scenario whose bandwidth range is `bandwidth.min_kbps`..`max_kbps` and
    altitude range `altitude.z_min_m`..`z_max_m` (ch. 4, 5, 7), Eq. (4.19)."""
    return AltitudeMap(
        sc.bandwidth.min_kbps, sc.bandwidth.max_kbps, sc.altitude.z_min_m, sc.altitude.z_max_m
    )


def build_transport(comm: CommConfig) -> Transport:
    """The channel of `comm`: the ideal transport, or the lossy/delayed one (seeded by the
    run's seed when the mission resets it)."""
    if comm.ideal:
        return IdealTransport()
    return LossyTransport(
        loss=comm.loss, delay_steps=comm.delay_steps, jitter_steps=comm.jitter_steps
    )


def build_plant(
    cfg: PlantConfig, model: Dynamics, x0: np.ndarray, *, ts: float, seed: int
) -> Plant:
    """What the agents fly on, from the `plant` section: "model" is `model` itself, the object
    the agents' controllers predict with; "quadrotor" the rigid bodies under their low-level
    loop (`runtime.quadrotor`), "crazyflow" crazyflow's simulator (`runtime.crazyflow`, the
    extra), both taking `model`'s inputs and reporting states in its coordinates. x0
    (N, model.n_x) the initial states, ts the control period s, seed the run's (the gusts)."""
    params = QuadrotorParams(
        mass_kg=cfg.mass_kg,
        inertia_kgm2=tuple(cfg.inertia_kgm2),
        thrust_to_weight=cfg.thrust_to_weight,
        moment_scale_nm=cfg.moment_scale_nm,
    )
    gains = LowLevelGains(
        horizontal_kp=cfg.horizontal_kp,
        horizontal_ki=cfg.horizontal_ki,
        vertical_kp=cfg.vertical_kp,
        vertical_ki=cfg.vertical_ki,
        tilt_max_deg=cfg.tilt_max_deg,
        attitude_bandwidth_hz=cfg.attitude_bandwidth_hz,
        attitude_damping=cfg.attitude_damping,
    )
    if cfg.kind == "model":
        plant: Plant = ModelPlant(model, x0)
    elif cfg.kind == "crazyflow":
        from mascot.runtime.crazyflow import CrazyflowPlant

        try:
            plant = CrazyflowPlant(model, x0, ts=ts, params=params, gains=gains)
        except ImportError as exc:
            raise ConfigError(f"plant.kind: {exc}") from None
        except ValueError as exc:  # the control period against its rates
            raise ConfigError(str(exc)) from None
    else:
        plant = QuadrotorPlant(
            model,
            x0,
            ts=ts,
            rate_hz=cfg.rate_hz,
            params=params,
            gains=gains,
            gust_std_n=cfg.gust_std_n,
            gust_time_s=cfg.gust_time_s,
            seed=seed,
        )
    return CommandDelay(plant) if cfg.command_delay_steps else plant


def build_sensors(cfg: SensorsConfig, field: BandwidthField, seed: int) -> BandwidthSensors:
    """The drones' sensors over `field`, with the `sensors` section's noise seeded by `seed`."""
    return BandwidthSensors(
        field,
        position_noise_m=cfg.position_noise_m,
        velocity_noise_mps=cfg.velocity_noise_mps,
        seed=seed,
    )
