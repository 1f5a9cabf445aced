"""Scenario files: pydantic models of the TOML keys (every key documented in docs/scenarios.md).

A file states what it describes with `kind` (and, for swarms, `strategy`); `parse_scenario`
dispatches on them. Every model forbids unknown keys, so a typo is an error naming the key.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = [
    "MAX_AGENT_STEPS",
    "MAX_STEPS",
    "AltitudeConfig",
    "AreaConfig",
    "BandwidthConfig",
    "CameraConfig",
    "FollowerRecoveryWeights",
    "FollowerTrackingWeights",
    "LeaderRecoveryWeights",
    "LeaderTrackingWeights",
    "NmpcConfig",
    "OutputConfig",
    "PathConfig",
    "RecoveryConfig",
    "RoadPath",
    "SafetyConfig",
    "ScenarioBase",
    "SemicirclePath",
    "SimulationConfig",
    "SinePath",
    "SwarmConfig",
    "SwarmPathScenario",
]

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]

# A swarm run keeps its whole trace in memory: at most this many control steps, and this many
# agent-steps (steps x agents), about 3 GB of trace (docs/scenarios.md).
MAX_STEPS = 2_000_000
MAX_AGENT_STEPS = 20_000_000


def check_run_length(max_time_s: float, ts_s: float, n_agents: int) -> None:
    """ValueError naming `simulation.max_time_s` if the run would not fit the trace caps."""
    steps = max_time_s / ts_s
    limit = min(MAX_STEPS, MAX_AGENT_STEPS / n_agents)
    if steps > limit:
        raise ValueError(
            f"simulation.max_time_s: {max_time_s:g} s at simulation.ts_s = {ts_s:g} s is "
            f"{steps:.3g} steps of {n_agents} agents; a run keeps its trace in memory and may "
            f"have at most {limit:,.0f} steps here (max_time_s <= {limit * ts_s:,.0f} s)"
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


class _Strict(BaseModel):
    """Base of every scenario section: unknown keys and non-finite numbers are errors."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class SimulationConfig(_Strict):
    ts_s: Positive = 0.1
    max_time_s: Positive = 900.0


class AreaConfig(_Strict):
    """Rectangular target area [0, width] x [0, height], m."""

    width_m: Positive = 160.0
    height_m: Positive = 100.0


class BandwidthConfig(_Strict):
    min_kbps: Positive = 500.0
    max_kbps: Positive = 5000.0
    cell_m: Positive = 25.0
    interpolation: Literal["linear", "nearest"] = "linear"

    @model_validator(mode="after")
    def _order(self) -> BandwidthConfig:
        if self.min_kbps >= self.max_kbps:
            raise ValueError(f"min_kbps: must be < max_kbps ({self.max_kbps}), got {self.min_kbps}")
        return self


class AltitudeConfig(_Strict):
    """Altitude bounds (4.4), also the range of the bandwidth map (4.19)."""

    z_min_m: Positive = 4.0
    z_max_m: Positive = 10.0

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
    aperture_deg: Annotated[float, Field(gt=0, lt=180)] = 90.0


class SwarmConfig(_Strict):
    n_agents: Annotated[int, Field(ge=2, le=20)] = 5
    initial_altitude_m: Positive = 6.0
    initial_spacing_m: Positive = 6.0
    actuation_graph: Literal["star", "star_chain"] = "star"


class SinePath(_Strict):
    kind: Literal["sine"] = "sine"
    x_start_m: float = 20.0
    x_end_m: float = 140.0
    y_center_m: float = 50.0
    amplitude_m: NonNegative = 20.0
    periods: Positive = 1.0
    speed_mps: Positive | None = None

    @model_validator(mode="after")
    def _order(self) -> SinePath:
        if self.x_end_m <= self.x_start_m:
            raise ValueError(f"x_end_m: must be > x_start_m ({self.x_start_m}), got {self.x_end_m}")
        return self


class SemicirclePath(_Strict):
    kind: Literal["semicircle"] = "semicircle"
    center_x_m: float = 80.0
    center_y_m: float = 20.0
    radius_m: Positive = 45.0
    speed_mps: Positive | None = None


class RoadPath(_Strict):
    kind: Literal["road"] = "road"
    waypoints_m: Annotated[list[tuple[float, float]], Field(min_length=2)] = [
        (20.0, 25.0),
        (70.0, 25.0),
        (70.0, 75.0),
        (140.0, 75.0),
    ]
    corner_radius_m: NonNegative = 15.0
    speed_mps: Positive | None = None


PathConfig = Annotated[SinePath | SemicirclePath | RoadPath, Field(discriminator="kind")]


class LeaderTrackingWeights(_Strict):
    """J_1,T, Eq. (4.9); Table 4.1 read with its header shift undone (DESIGN.md)."""

    w_p: NonNegative = 1.5
    w_z: NonNegative = 5.0
    w_u: NonNegative = 0.001
    w_du: NonNegative = 0.001


class FollowerTrackingWeights(_Strict):
    """J_i,T, Eq. (4.10)."""

    w_l: NonNegative = 0.5
    w_z: NonNegative = 1.5
    w_u: NonNegative = 0.001
    w_du: NonNegative = 0.001


class LeaderRecoveryWeights(_Strict):
    """J_1,S, Eq. (4.16): no path term."""

    w_z: NonNegative = 0.5
    w_u: NonNegative = 0.001
    w_du: NonNegative = 0.001


class FollowerRecoveryWeights(_Strict):
    """J_i,S, Eq. (4.17): no input terms, J_f over the actuation graph."""

    w_l: NonNegative = 1.5
    w_z: NonNegative = 1.5
    w_f: NonNegative = 0.3


class WeightsConfig(_Strict):
    leader_tracking: LeaderTrackingWeights = LeaderTrackingWeights()
    follower_tracking: FollowerTrackingWeights = FollowerTrackingWeights()
    leader_recovery: LeaderRecoveryWeights = LeaderRecoveryWeights()
    follower_recovery: FollowerRecoveryWeights = FollowerRecoveryWeights()


class NmpcConfig(_Strict):
    backend: Literal["rti", "exact"] = "rti"
    np: Annotated[int, Field(ge=1, le=50)] = 5
    nc: Annotated[int, Field(ge=1, le=50)] = 2
    r_overlap: Annotated[float, Field(gt=0, lt=1)] = 0.4
    r_safe_m: Positive = 2.0
    collision_margin_m: NonNegative = 0.4
    leader_uxy_max_mps: Positive = 0.7
    follower_uxy_max_mps: Positive = 1.0
    uz_max_mps: Positive = 0.1
    du_max_mps: Positive = 0.1
    smooth_eps_m: Positive = 0.05
    collision_penalty: Positive = 1000.0
    weights: WeightsConfig = WeightsConfig()

    @model_validator(mode="after")
    def _horizons(self) -> NmpcConfig:
        if self.nc > self.np:
            raise ValueError(f"nc: must be <= np ({self.np}), got {self.nc}")
        return self


class RecoveryConfig(_Strict):
    """Risk of detachment (Sec. 4.3), from the actuation-graph neighbours' FoV squares.

    The overlap of neighbours i, j is 1 - ||X_i - X_j||_inf / (R_i + R_j): the overlapping
    fraction of a frame along the worst axis (exact for equal altitudes; 0 when the squares
    stop overlapping). The swarm enters recovery when some overlap drops below `enter_overlap`
    and returns to tracking when every overlap is back above `exit_overlap` (hysteresis), the
    band photogrammetry asks of frames to be stitched.
    """

    enter_overlap: Annotated[float, Field(ge=0, lt=1)] = 0.35
    exit_overlap: Annotated[float, Field(gt=0, lt=1)] = 0.5

    @model_validator(mode="after")
    def _hysteresis(self) -> RecoveryConfig:
        if self.exit_overlap <= self.enter_overlap:
            raise ValueError(
                f"exit_overlap: must be > enter_overlap ({self.enter_overlap}), "
                f"got {self.exit_overlap}"
            )
        return self


class SafetyConfig(_Strict):
    """The safety filter of `controllers.safety_filter` (beyond the thesis): every agent's
    command is limited so the agents always keep 2 R_safe apart, Eq. (4.5)."""

    filter: bool = True


class MetricsConfig(_Strict):
    transient_s: NonNegative = 60.0


class OutputConfig(_Strict):
    plots: bool = True
    animate: bool = False


class ScenarioBase(_Strict):
    """Keys every scenario file has, whatever it describes."""

    name: str = "unnamed"
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0


class SwarmPathScenario(ScenarioBase):
    """Leader-follower swarm on a predefined path, thesis ch. 4."""

    kind: Literal["swarm"] = "swarm"
    strategy: Literal["predefined_path"] = "predefined_path"
    simulation: SimulationConfig = SimulationConfig()
    area: AreaConfig = AreaConfig()
    bandwidth: BandwidthConfig = BandwidthConfig()
    altitude: AltitudeConfig = AltitudeConfig()
    camera: CameraConfig = CameraConfig()
    swarm: SwarmConfig = SwarmConfig()
    path: PathConfig = SinePath()
    nmpc: NmpcConfig = NmpcConfig()
    recovery: RecoveryConfig = RecoveryConfig()
    safety: SafetyConfig = SafetyConfig()
    metrics: MetricsConfig = MetricsConfig()
    output: OutputConfig = OutputConfig()

    @property
    def path_speed_mps(self) -> float:
        """Speed of the leader's reference along the path (default: its speed limit)."""
        return self.path.speed_mps or self.nmpc.leader_uxy_max_mps

    @model_validator(mode="after")
    def _physical(self) -> SwarmPathScenario:
        nm = self.nmpc
        self.altitude.check_start(self.swarm.initial_altitude_m, "swarm.initial_altitude_m")
        if nm.leader_uxy_max_mps > nm.follower_uxy_max_mps:
            raise ValueError(
                f"nmpc.leader_uxy_max_mps: must be <= nmpc.follower_uxy_max_mps "
                f"({nm.follower_uxy_max_mps:g}): followers slower than the leader cannot keep "
                f"their overlap with it, got {nm.leader_uxy_max_mps:g}"
            )
        if self.path_speed_mps > nm.leader_uxy_max_mps:
            raise ValueError(
                f"path.speed_mps: must be <= nmpc.leader_uxy_max_mps ({nm.leader_uxy_max_mps:g})"
                f": the leader cannot keep up with a faster reference, got {self.path_speed_mps:g}"
            )
        check_sample_time(
            self.simulation.ts_s, nm.follower_uxy_max_mps, 2 * nm.r_safe_m,
            "nmpc.follower_uxy_max_mps",
        )  # fmt: skip
        check_run_length(self.simulation.max_time_s, self.simulation.ts_s, self.swarm.n_agents)
        return self
