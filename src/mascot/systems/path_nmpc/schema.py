"""The ch. 4 scenario: a leader-follower swarm on a predefined path (docs/scenarios.md)."""

from __future__ import annotations

from typing import Literal

from pydantic import model_validator

from mascot.scenarios.schema import OutputConfig, ScenarioBase
from mascot.swarm.leader_follower.schema import (
    MetricsConfig,
    NmpcConfig,
    RecoveryConfig,
    SafetyConfig,
    check_leader_follower,
)
from mascot.swarm.schema import (
    AltitudeConfig,
    AreaConfig,
    BandwidthConfig,
    CameraConfig,
    CommConfig,
    PathConfig,
    PlantConfig,
    SensorsConfig,
    SimulationConfig,
    SinePath,
    SwarmConfig,
    check_bandwidth_nodes,
    check_plant,
)

__all__ = ["SwarmPathScenario"]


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
    comm: CommConfig = CommConfig()
    plant: PlantConfig = PlantConfig()
    sensors: SensorsConfig = SensorsConfig()
    metrics: MetricsConfig = MetricsConfig()
    output: OutputConfig = OutputConfig()

    @property
    def path_speed_mps(self) -> float:
        """Speed of the leader's reference along the path (default: its speed limit)."""
        return self.path.speed_mps or self.nmpc.leader_uxy_max_mps

    @model_validator(mode="after")
    def _physical(self) -> SwarmPathScenario:
        check_plant(self.plant)
        nm = self.nmpc
        if self.path_speed_mps > nm.leader_uxy_max_mps:
            raise ValueError(
                f"path.speed_mps: must be <= nmpc.leader_uxy_max_mps ({nm.leader_uxy_max_mps:g})"
                f": the leader cannot keep up with a faster reference, got {self.path_speed_mps:g}"
            )
        check_leader_follower(self)
        check_bandwidth_nodes(self.area, self.bandwidth)
        return self
