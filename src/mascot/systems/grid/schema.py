"""Scenario files of the grid formation (thesis ch. 7): `kind = "swarm"`, `strategy = "grid"`.

Every key is documented in docs/scenarios.md. The shared sections (area, bandwidth, altitude,
camera, path) are the ch. 4 ones, so a comparison can give both strategies the same values.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from mascot.planners.grid_formation import check_admissible
from mascot.scenarios.schema import (
    OutputConfig,
    Range,
    ScenarioBase,
    _Strict,
    check_run_length,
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
    SinePath,
    check_bandwidth_nodes,
    check_plant,
    check_sample_time,
)

__all__ = ["MAX_GRID_CELLS", "GridConfig", "SwarmGridScenario"]

# More cells than this is refused: memory grows with cells x steps (1,000 cells took 4.9 GB).
MAX_GRID_CELLS = 100

THREE_BY_THREE = [(i, j) for i in (0, 1, -1) for j in (0, 1, -1)]
DEFAULT_PATH_SPEED_MPS = 0.3  # see docs/thesis-notes.md: the pursuit lag must stay below gamma


# The physical ranges (docs/scenarios.md states each beside its key).
Speed = Range(0.01, 20, "m/s", "1 cm/s up to a multirotor's 20 m/s; Sec. 7.4: M = 1 m/s")
_GAINS = "Sec. 7.3: any gain greater than 0 is stable; Sec. 7.4 sets 5"
# A cell's row or column: an admissible grid of at most MAX_GRID_CELLS cells reaches no further.
CellIndex = Range(
    -(MAX_GRID_CELLS - 1),
    MAX_GRID_CELLS - 1,
    "",
    f"a grid of at most {MAX_GRID_CELLS} cells reaches no further from the leader",
    integer=True,
)


class GridSimulation(_Strict):
    ts_s: Range(0, 10, "s", "a control period; Sec. 7.4 runs at 100 Hz", open_low=True) = 0.01
    max_time_s: Range(
        0, 1e6, "s", "up to 11.6 days; a run's trace caps its steps further", open_low=True
    ) = 600.0


class GridConfig(_Strict):
    """The formation (Definition 1), the controller (7.27) and how the swarm gets into it."""

    cells: Annotated[
        list[tuple[CellIndex, CellIndex]], Field(min_length=1, max_length=MAX_GRID_CELLS)
    ] = THREE_BY_THREE
    kp: Range(0.01, 100, "1/s^2", _GAINS) = 5.0
    kd: Range(0.01, 100, "1/s", _GAINS) = 5.0
    m_mps: Speed = 1.0
    gamma_m: Range(0, 1e4, "m", "narrower than a footprint; Sec. 7.4: 2 m") = 2.0
    corner_rule: Literal["blend", "thesis"] = "blend"
    initial_altitude_m: Range(
        0, 1000, "m", "a drone flies below 1 km; Sec. 7.4: 6 m", open_low=True
    ) = 6.0
    r_safe_m: Range(0.01, 100, "m", "a 1 cm to 100 m safety radius; Sec. 7.4: 2 m") = 2.0
    start: Literal["grid", "random"] = "grid"
    start_box_m: Range(0, 1e4, "m", "agents scattered over up to 10 km", open_low=True) = 60.0
    start_min_separation_m: Range(
        0, 1e4, "m", "agents up to 10 km apart, as the box allows", open_low=True
    ) = 6.0
    rendezvous_speed_mps: Speed = 0.5
    rendezvous_tolerance_m: Range(0.001, 100, "m", "1 mm to 100 m (and per second)") = 0.1

    @field_validator("cells")
    @classmethod
    def _admissible(cls, cells: list[tuple[int, int]]) -> list[tuple[int, int]]:
        return check_admissible(cells, key="grid.cells")  # a ConfigError is a ValueError

    @model_validator(mode="after")
    def _rendezvous(self) -> GridConfig:
        if self.rendezvous_speed_mps >= self.m_mps:
            raise ValueError(
                f"grid.rendezvous_speed_mps: must be < grid.m_mps ({self.m_mps}), "
                f"got {self.rendezvous_speed_mps}"
            )
        need = 2 * np.sqrt(2) * self.r_safe_m  # D / sqrt(2) >= 2 r_safe, planners.rendezvous
        if self.start == "random" and self.start_min_separation_m < need:
            raise ValueError(
                f"grid.start_min_separation_m: must be >= 2 sqrt(2) r_safe_m = {need:.2f} m so "
                f"the rendezvous keeps agents {2 * self.r_safe_m} m apart, "
                f"got {self.start_min_separation_m}"
            )
        return self


class GridMetricsConfig(_Strict):
    sample_s: Range(0, 1e6, "s", "no longer than simulation.max_time_s", open_low=True) = 0.1


class SwarmGridScenario(ScenarioBase):
    """Grid formation with the bounded-velocity controller on a predefined path, thesis ch. 7."""

    kind: Literal["swarm"] = "swarm"
    strategy: Literal["grid"] = "grid"
    simulation: GridSimulation = GridSimulation()
    area: AreaConfig = AreaConfig()
    bandwidth: BandwidthConfig = BandwidthConfig()
    altitude: AltitudeConfig = AltitudeConfig(z_min_m=6.0, z_max_m=15.0)
    camera: CameraConfig = CameraConfig()
    grid: GridConfig = GridConfig()
    path: PathConfig = SinePath()
    comm: CommConfig = CommConfig()
    plant: PlantConfig = PlantConfig()
    sensors: SensorsConfig = SensorsConfig()
    metrics: GridMetricsConfig = GridMetricsConfig()
    output: OutputConfig = OutputConfig()

    @property
    def path_speed_mps(self) -> float:
        return self.path.speed_mps or DEFAULT_PATH_SPEED_MPS

    @model_validator(mode="after")
    def _consistent(self) -> SwarmGridScenario:
        check_plant(self.plant)
        g = self.grid
        self.altitude.check_start(g.initial_altitude_m, "grid.initial_altitude_m")
        if self.path_speed_mps >= g.m_mps:
            raise ValueError(
                f"path.speed_mps: must be < grid.m_mps ({g.m_mps}): the leader cannot keep up "
                f"with a faster reference, got {self.path_speed_mps}"
            )
        d0 = g.initial_altitude_m * np.tan(np.deg2rad(self.camera.aperture_deg) / 2)
        if g.gamma_m >= 2 * d0:
            raise ValueError(
                f"grid.gamma_m: must be < a footprint's side at the initial altitude "
                f"({2 * d0:.2f} m), got {g.gamma_m}"
            )
        check_sample_time(self.simulation.ts_s, g.m_mps, 2 * g.r_safe_m, "grid.m_mps")
        check_run_length(self.simulation.max_time_s, self.simulation.ts_s, len(g.cells))
        check_bandwidth_nodes(self.area, self.bandwidth)
        if self.metrics.sample_s < self.simulation.ts_s:
            raise ValueError(
                f"metrics.sample_s: must be >= simulation.ts_s ({self.simulation.ts_s}), "
                f"got {self.metrics.sample_s}"
            )
        if self.metrics.sample_s > self.simulation.max_time_s:
            raise ValueError(
                f"metrics.sample_s: must be <= simulation.max_time_s "
                f"({self.simulation.max_time_s:g} s): the mission is sampled at least at its "
                f"start and end, got {self.metrics.sample_s:g}"
            )
        return self
