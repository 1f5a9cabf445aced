"""The scenario sections every swarm shares (area, bandwidth, altitude, camera, swarm, paths,
the communication channel, the plant), and the checks on them (every key documented in
docs/scenarios.md). A swarm system states its scenario model from these and
`mascot.scenarios.schema`'s base.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
import shapely
from pydantic import (
    Field,
    SerializerFunctionWrapHandler,
    field_validator,
    model_serializer,
    model_validator,
)
from shapely.geometry.polygon import orient

from mascot.scenarios.schema import Range, _Strict

__all__ = [
    "AltitudeConfig",
    "AreaConfig",
    "BandwidthConfig",
    "BandwidthHotspot",
    "CameraConfig",
    "CommConfig",
    "PathConfig",
    "PlantConfig",
    "RoadPath",
    "SemicirclePath",
    "SensorsConfig",
    "SimulationConfig",
    "SinePath",
    "SwarmConfig",
    "check_plant",
    "check_sample_time",
]


# The physical ranges of the shared sections (docs/scenarios.md states each beside its key).
Coordinate = Range(-1e5, 1e5, "m", "a swarm's world lies within 100 km of its origin")
Extent = Range(0, 1e5, "m", "an area up to 100 km across", open_low=True)
Bandwidth = Range(0, 1e7, "kbit/s", "a link of up to 10 Gbit/s", open_low=True)
Altitude = Range(0, 1000, "m", "a drone flies below 1 km", open_low=True)
PathSpeed = Range(0, 20, "m/s", "a multirotor cruises below 20 m/s", open_low=True)
# The random bandwidth field of `uniform` has one node per cell_m over the area's bounding box.
MAX_BANDWIDTH_NODES = 10_000_000


def check_bandwidth_nodes(area: AreaConfig, bandwidth: BandwidthConfig) -> None:
    """ValueError naming `bandwidth.cell_m` if the uniform field's node grid over the area
    would exceed MAX_BANDWIDTH_NODES (80 MB of float64), before anything is allocated."""
    xmin, ymin, xmax, ymax = area.bounds
    c = bandwidth.cell_m
    nodes = (math.floor((xmax - xmin) / c) + 2) * (math.floor((ymax - ymin) / c) + 2)
    if nodes > MAX_BANDWIDTH_NODES:
        # The smallest cell within the budget: (w / c + 2)(h / c + 2) = N solved for c.
        w, h, n = xmax - xmin, ymax - ymin, MAX_BANDWIDTH_NODES - 4
        least = ((w + h) + math.sqrt((w + h) ** 2 + n * w * h)) / n
        raise ValueError(
            f"bandwidth.cell_m: a {c:g} m cell over the {xmax - xmin:g} x {ymax - ymin:g} m area "
            f"is {nodes:.3g} bandwidth nodes; at most {MAX_BANDWIDTH_NODES:,} "
            f"(cell_m >= {math.ceil(least * 1e4) / 1e4:g} m here)"
        )


def check_sample_time(ts_s: float, speed_mps: float, safety_m: float, speed_key: str) -> None:
    """ValueError naming `simulation.ts_s` if two agents at `speed_mps` per axis could close
    in by the safety distance within one step (and so pass each other between samples)."""
    closing = 2 * np.sqrt(2) * speed_mps * ts_s
    if closing >= safety_m:
        raise ValueError(
            f"simulation.ts_s: at {ts_s:g} s two agents at {speed_key} = {speed_mps:g} m/s per "
            f"axis close in by up to {closing:.2f} m in one step, not below the safety "
            f"distance {safety_m:g} m (they could pass each other between samples); "
            f"use ts_s < {safety_m / (2 * np.sqrt(2) * speed_mps):.3g} s"
        )


class SimulationConfig(_Strict):
    ts_s: Range(
        0, 10, "s", "a control period; the thesis' loops run at 10-100 Hz", open_low=True
    ) = 0.1
    max_time_s: Range(
        0, 1e6, "s", "up to 11.6 days; a run's trace caps its steps further", open_low=True
    ) = 900.0


class AreaConfig(_Strict):
    """The target area, m: the polygon `vertices`, or the rectangle [0, width] x [0, height].

    `vertices` lists the corners in order around the boundary (either sense, not closed); the
    polygon must be simple (no self-intersection) with a positive area. `width_m`/`height_m`
    are the rectangle shorthand and may not be given along with `vertices`.
    """

    width_m: Extent = 160.0
    height_m: Extent = 100.0
    vertices: list[tuple[Coordinate, Coordinate]] | None = None

    @field_validator("vertices")
    @classmethod
    def _simple_polygon(
        cls, v: list[tuple[float, float]] | None
    ) -> list[tuple[float, float]] | None:
        if v is None:
            return v
        if len(v) < 3:
            raise ValueError(f"area.vertices: a polygon needs at least 3 vertices, got {len(v)}")
        if shapely.MultiPoint(v).convex_hull.area == 0:
            raise ValueError("area.vertices: must enclose a positive area, got vertices on a line")
        polygon = shapely.Polygon(v)
        if not polygon.is_valid:
            raise ValueError(
                "area.vertices: must be a simple polygon listed in order around its boundary, "
                f"got a self-intersecting one ({shapely.is_valid_reason(polygon)})"
            )
        return v

    @model_validator(mode="after")
    def _one_form(self) -> AreaConfig:
        given = [f"area.{k}" for k in ("width_m", "height_m") if k in self.model_fields_set]
        if self.vertices is not None and given:
            raise ValueError(
                "area.vertices: give either the polygon or the rectangle shorthand "
                f"area.width_m/area.height_m, not both (got {' and '.join(given)})"
            )
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler: SerializerFunctionWrapHandler) -> dict[str, object]:
        """A polygon area dumps without the shorthand's defaults, so its dump validates."""
        data = handler(self)
        if self.vertices is not None:
            data.pop("width_m", None)
            data.pop("height_m", None)
        return data

    @property
    def polygon(self) -> shapely.Polygon:
        """The area as a counter-clockwise polygon, m; the shorthand's corners are (0, 0),
        (width, 0), (width, height), (0, height)."""
        w, h = self.width_m, self.height_m
        return orient(shapely.Polygon(self.vertices or [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]))

    @property
    def vertices_array(self) -> np.ndarray:
        """(V, 2) m, the polygon's vertices counter-clockwise (not closed)."""
        return np.asarray(self.polygon.exterior.coords)[:-1]

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) m of the area."""
        return tuple(float(b) for b in self.polygon.bounds)


class BandwidthHotspot(_Strict):
    """One Gaussian hotspot of Eq. (6.6) for `bandwidth.kind = "hotspots"`: centre (x_m, y_m) m,
    `peak_kbps` kbit/s added to the base at the centre, width `sigma_m` m."""

    x_m: Coordinate
    y_m: Coordinate
    peak_kbps: Bandwidth
    sigma_m: Extent


class BandwidthConfig(_Strict):
    """The swarm's bandwidth profile, kbit/s (docs/scenarios.md lists which `kind` reads which
    key): `uniform` random values on grid nodes (Sec. 4.6), the abrupt steps of Sec. 5.6.3
    (`diagonal` Case 1, `horizontal` Case 2; ramped over `transition_m` m if > 0), or Gaussian
    `hotspots` over the base `min_kbps` (Eq. (6.6)). `min_kbps`/`max_kbps` are also the b_min,
    b_max of the altitude map (4.19). `cell_m` spaces the random nodes of `uniform` and, for
    the other kinds, only the nodes the plots draw."""

    kind: Literal["uniform", "diagonal", "horizontal", "hotspots"] = "uniform"
    min_kbps: Bandwidth = 500.0
    max_kbps: Bandwidth = 5000.0
    cell_m: Range(0.01, 1e5, "m", "a node spacing from 1 cm to 100 km") = 25.0
    interpolation: Literal["linear", "nearest"] = "linear"
    transition_m: Range(0, 1e5, "m", "a ramp no wider than 100 km") = 0.0
    # Placed for the default 160 x 100 m area: the first brings the peak to max_kbps.
    hotspots: list[BandwidthHotspot] = [
        BandwidthHotspot(x_m=40.0, y_m=65.0, peak_kbps=4500.0, sigma_m=25.0),
        BandwidthHotspot(x_m=120.0, y_m=30.0, peak_kbps=3000.0, sigma_m=20.0),
    ]

    @model_validator(mode="after")
    def _order(self) -> BandwidthConfig:
        if self.min_kbps >= self.max_kbps:
            raise ValueError(f"min_kbps: must be < max_kbps ({self.max_kbps}), got {self.min_kbps}")
        return self


class AltitudeConfig(_Strict):
    """Altitude bounds (4.4), also the range of the bandwidth map (4.19)."""

    z_min_m: Altitude = 4.0
    z_max_m: Altitude = 10.0

    def check_start(self, z0: float, key: str) -> None:
        """A start altitude z0 (m) must lie in the bounds; ValueError naming `key` otherwise."""
        if not self.z_min_m <= z0 <= self.z_max_m:
            raise ValueError(
                f"{key}: must lie in [altitude.z_min_m, altitude.z_max_m]"
                f" = [{self.z_min_m}, {self.z_max_m}], got {z0}"
            )

    @model_validator(mode="after")
    def _order(self) -> AltitudeConfig:
        if self.z_min_m >= self.z_max_m:
            raise ValueError(f"z_min_m: must be < z_max_m ({self.z_max_m}), got {self.z_min_m}")
        return self


class CameraConfig(_Strict):
    aperture_deg: Range(
        1,
        170,
        "deg",
        "a camera's field of view, from a telephoto lens' 1 deg; tan(phi/2) grows without "
        "bound at 180",
    ) = 90.0


class SwarmConfig(_Strict):
    n_agents: Range(2, 20, "", "a leader and up to 19 followers (ch. 4, 5)", integer=True) = 5
    initial_altitude_m: Altitude = 6.0
    initial_spacing_m: Range(
        0, 1e4, "m", "followers start within 10 km of the leader", open_low=True
    ) = 6.0
    actuation_graph: Literal["star", "star_chain"] = "star"


class SinePath(_Strict):
    kind: Literal["sine"] = "sine"
    x_start_m: Coordinate = 20.0
    x_end_m: Coordinate = 140.0
    y_center_m: Coordinate = 50.0
    amplitude_m: Range(0, 1e5, "m", "a sine within the world's 100 km") = 20.0
    periods: Range(0, 1e4, "", "up to 10,000 periods of the sine", open_low=True) = 1.0
    speed_mps: PathSpeed | None = None

    @model_validator(mode="after")
    def _order(self) -> SinePath:
        if self.x_end_m <= self.x_start_m:
            raise ValueError(f"x_end_m: must be > x_start_m ({self.x_start_m}), got {self.x_end_m}")
        return self


class SemicirclePath(_Strict):
    kind: Literal["semicircle"] = "semicircle"
    center_x_m: Coordinate = 80.0
    center_y_m: Coordinate = 20.0
    radius_m: Range(0, 1e5, "m", "a path within the world's 100 km", open_low=True) = 45.0
    speed_mps: PathSpeed | None = None


class RoadPath(_Strict):
    kind: Literal["road"] = "road"
    waypoints_m: Annotated[
        list[tuple[Coordinate, Coordinate]], Field(min_length=2, max_length=10_000)
    ] = [
        (20.0, 25.0),
        (70.0, 25.0),
        (70.0, 75.0),
        (140.0, 75.0),
    ]
    corner_radius_m: Range(0, 1e5, "m", "a corner within the world's 100 km") = 15.0
    speed_mps: PathSpeed | None = None


PathConfig = Annotated[SinePath | SemicirclePath | RoadPath, Field(discriminator="kind")]


# The longest a copy may be held on the channel (1,000 control steps: 100 s at 10 Hz).
MAX_DELAY_STEPS = 1000


class CommConfig(_Strict):
    """The channel between the agents (`runtime.transport.LossyTransport`), the same in every
    swarm: each copy of a message (one per recipient) is lost with probability `loss`, drawn
    from the scenario's seed, and one that gets through arrives `delay_steps` control steps
    later than on an ideal channel, plus a uniform 0..`jitter_steps` more drawn per copy (so
    copies can overtake each other). All zero: the ideal channel."""

    loss: Annotated[float, Field(ge=0, lt=1)] = 0.0
    delay_steps: Range(
        0, MAX_DELAY_STEPS, "steps", "a copy held longer is as good as lost", integer=True
    ) = 0
    jitter_steps: Range(
        0, MAX_DELAY_STEPS, "steps", "a copy held longer is as good as lost", integer=True
    ) = 0

    @property
    def ideal(self) -> bool:
        return self.loss == 0 and self.delay_steps == 0 and self.jitter_steps == 0


class PlantConfig(_Strict):
    """What the agents fly on (`mascot.swarm.world.build_plant`): "model", the controller's own
    prediction model, the same object the agents' controllers predict with; "quadrotor", a
    rigid-body Crazyflie 2.x (Table 6.1) under the cascaded PI-PD velocity loop of Sec. 6.6.2
    (`runtime.quadrotor`); "crazyflow", the same commands on crazyflow's simulator (the extra
    `mascot[crazyflow]`, `runtime.crazyflow`). The rigid-body keys apply to "quadrotor" (the
    mass, the inertia and the velocity stages' gains also to "crazyflow");
    `command_delay_steps` to every kind."""

    kind: Literal["model", "quadrotor", "crazyflow"] = "model"
    # The loop ticks ceil(rate_hz ts) times per control step (12 at 10 Hz, 2 at ch. 7's 100 Hz).
    rate_hz: Range(1, 10000, "Hz", "a flight controller's loop; the thesis' runs at 120 Hz") = 120.0
    mass_kg: Range(
        0, 100, "kg", "Table 6.1: 0.028 kg; a multirotor below 100 kg", open_low=True
    ) = 0.028
    inertia_kgm2: tuple[
        Range(0, 100, "kg m^2", "Table 6.1: 1.4e-5, 1.4e-5, 2.17e-5", open_low=True),
        Range(0, 100, "kg m^2", "Table 6.1: 1.4e-5, 1.4e-5, 2.17e-5", open_low=True),
        Range(0, 100, "kg m^2", "Table 6.1: 1.4e-5, 1.4e-5, 2.17e-5", open_low=True),
    ] = (1.4e-5, 1.4e-5, 2.17e-5)
    thrust_to_weight: Range(
        1, 20, "-", "Table 6.1: 1.9; below 1 it cannot hover", open_low=True
    ) = 1.9
    moment_scale_nm: Range(0, 100, "N m", "Table 6.1: 2e-4 N m", open_low=True) = 2e-4
    horizontal_kp: Range(0, 1000, "1/s", "1 / 0.3 s: the lag tau of (6.3)", open_low=True) = (
        1.0 / 0.3
    )
    horizontal_ki: Range(0, 1000, "1/s^2", "0: a P loop") = 0.5
    vertical_kp: Range(0, 1000, "1/s", "1 / 0.3 s: the lag tau of (6.3)", open_low=True) = 1.0 / 0.3
    vertical_ki: Range(0, 1000, "1/s^2", "0: a P loop") = 0.5
    tilt_max_deg: Range(0, 60, "deg", "Sec. 6.6.2: 15 deg", open_low=True) = 15.0
    attitude_bandwidth_hz: Range(0, 100, "Hz", "Sec. 6.6.2: 3 Hz", open_low=True) = 3.0
    attitude_damping: Range(
        0, 10, "-", "zeta of the attitude PD; 1: critically damped", open_low=True
    ) = 1.0
    gust_std_n: Range(0, 100, "N", "0: no gusts; a Crazyflie weighs 0.27 N") = 0.0
    gust_time_s: Range(0, 1e4, "s", "the gusts' correlation time", open_low=True) = 1.0
    command_delay_steps: Range(
        0, 1, "steps", "0, or the one-step delay of a real link", integer=True
    ) = 0


def check_plant(plant: PlantConfig) -> None:
    """ValueError naming the first rigid-body key off its default for a plant kind it does not
    apply to."""
    # Its value, not whether it was given: a resolved scenario gives every key.
    default = PlantConfig()
    velocity_loop = ("horizontal_kp", "horizontal_ki", "vertical_kp", "vertical_ki", "tilt_max_deg")
    takes = {
        "model": (),
        "crazyflow": ("mass_kg", "inertia_kgm2", *velocity_loop),
        "quadrotor": None,
    }[plant.kind]
    if takes is None:
        return
    body = [
        k
        for k in PlantConfig.model_fields
        if k not in ("kind", "command_delay_steps", *takes)
        and getattr(plant, k) != getattr(default, k)
    ]
    if body:
        why = {
            "model": "the controllers' own model has no rigid body",
            "crazyflow": "crazyflow brings its own physics, rotors and attitude loop; it takes "
            "the mass, the inertia and the velocity stages' gains",
        }[plant.kind]
        raise ValueError(
            f'plant.{body[0]}: applies to plant.kind = "quadrotor", not "{plant.kind}" ({why})'
        )


class SensorsConfig(_Strict):
    """What a drone measures of itself each control step (`swarm.sensing`): its position and
    velocity with zero-mean Gaussian noise per axis, seeded by the run's seed (0: exact)."""

    position_noise_m: Range(0, 100, "m", "0: exact; GNSS is good to about 1 m") = 0.0
    velocity_noise_mps: Range(0, 100, "m/s", "0: exact") = 0.0
