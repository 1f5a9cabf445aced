"""The ch. 5 scenario: a leader-follower swarm whose leader plans its path online to cover a
convex target area (docs/scenarios.md)."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, Field, model_validator

from mascot.scenarios.schema import OutputConfig, Range, ScenarioBase, _Strict
from mascot.swarm.leader_follower.schema import (
    FollowerRecoveryWeights,
    FollowerTrackingWeights,
    LeaderRecoveryWeights,
    LeaderTrackingWeights,
    MetricsConfig,
    NmpcConfig,
    RecoveryConfig,
    SafetyConfig,
    WeightsConfig,
    check_leader_follower,
)
from mascot.swarm.schema import (
    AltitudeConfig,
    AreaConfig,
    BandwidthConfig,
    CameraConfig,
    CommConfig,
    PlantConfig,
    SensorsConfig,
    SimulationConfig,
    SwarmConfig,
    check_bandwidth_nodes,
    check_plant,
)

__all__ = [
    "BASELINE_BYTES_PER_CELL",
    "MAX_BASELINE_CELLS",
    "MAX_RASTER_CELLS",
    "RASTER_BYTES_PER_CELL",
    "OnlineCoverageScenario",
    "OnlineNmpcConfig",
    "PlannerConfig",
    "Weights51",
    "check_raster",
    "raster_margin_m",
]

# The coverage raster (`metrics.coverage_grid.CoverageGrid`) holds an int64 stamp per cell and
# the planner five bool masks over it (inside, above, left, right, bottom): 13 B a cell; the
# metrics recount the flown trace on a second raster of the same cells. At most this many cells
# (520 MB), one order finer than the shipped 0.25 m cells on the 100 x 60 m rectangle.
MAX_RASTER_CELLS = 40_000_000
RASTER_BYTES_PER_CELL = 13
# The boustrophedon baseline's plan samples the bandwidth field at every cell centre of its
# raster (float64 coordinates and samples: about 48 B a cell, measured), so fewer cells (480 MB).
MAX_BASELINE_CELLS = 10_000_000
BASELINE_BYTES_PER_CELL = 48


def _same(model: type[BaseModel], name: str) -> Any:
    """The type of `model`'s field `name` with its range, for a subclass that changes only the
    default (the ranges stay those of the section it specialises)."""
    field = model.model_fields[name]
    extra = (
        {} if field.json_schema_extra is None else {"json_schema_extra": field.json_schema_extra}
    )
    return Annotated[(field.annotation, *field.metadata, Field(**extra))]


class LeaderTracking51(LeaderTrackingWeights):
    """J_1,T with Table 5.1's values (consistent as printed, DESIGN.md)."""

    w_p: _same(LeaderTrackingWeights, "w_p") = 15.0
    w_z: _same(LeaderTrackingWeights, "w_z") = 2.0


class FollowerTracking51(FollowerTrackingWeights):
    """J_i,T, Table 5.1."""

    w_l: _same(FollowerTrackingWeights, "w_l") = 1.5
    w_z: _same(FollowerTrackingWeights, "w_z") = 3.0


class LeaderRecovery51(LeaderRecoveryWeights):
    """J_1,S, Table 5.1."""

    w_z: _same(LeaderRecoveryWeights, "w_z") = 2.0


class FollowerRecovery51(FollowerRecoveryWeights):
    """J_i,S, Table 5.1."""

    w_l: _same(FollowerRecoveryWeights, "w_l") = 3.0
    w_z: _same(FollowerRecoveryWeights, "w_z") = 3.0
    w_f: _same(FollowerRecoveryWeights, "w_f") = 1.0


class Weights51(WeightsConfig):
    """Table 5.1: every weight a ch. 5 file leaves out takes its Table 5.1 value (not ch. 4's
    Table 4.1), also when the file sets only some weights of a cost."""

    leader_tracking: LeaderTracking51 = LeaderTracking51()
    follower_tracking: FollowerTracking51 = FollowerTracking51()
    leader_recovery: LeaderRecovery51 = LeaderRecovery51()
    follower_recovery: FollowerRecovery51 = FollowerRecovery51()


class OnlineNmpcConfig(NmpcConfig):
    """The ch. 4 NMPC without the Delta u constraint (Sec. 5.2: "the constraint regarding the
    changes of the control input has been omitted"); weights of Table 5.1."""

    du_max_mps: _same(NmpcConfig, "du_max_mps") | None = None  # None: no (4.7), as in the thesis
    weights: Weights51 = Weights51()


# The reference's largest step per sample (Algorithm 1, line 1): 0.1 m in Sec. 5.6, i.e. 1 m/s
# at T_s = 0.1 s.
Step = Range(0, 2, "m per sample", "Sec. 5.6 uses 0.1 m; 2 m is 20 m/s at 10 Hz", open_low=True)


class PlannerConfig(_Strict):
    """The leader's online planner, Sec. 5.3 (Algorithm 1) and 5.5 (values of Sec. 5.6);
    `kind = "boustrophedon"` flies the lawnmower baseline instead (same swarm)."""

    kind: Literal["online", "boustrophedon"] = "online"
    dx_max_m: Step = 0.1  # maximum reference step along x per sample
    dy_max_m: Step = 0.1  # and along y
    l_thr_pct: Range(0, 100, "%", "an overlap percentage; Sec. 5.6 uses 20") = 20.0  # L_thr
    h_thr_pct: Range(0, 100, "%", "an overlap percentage; Sec. 5.6 uses 60", open_low=True) = 60.0
    # Eq. (5.6): a turn lasts ceil(gamma V + rho / |sigma|) steps.
    gamma: Range(
        0,
        1000,
        "steps per m",
        "Sec. 5.6 uses 15; at 1000 a turn outlasts any mission",
        open_low=True,
    ) = 15.0
    rho: Range(0, 1000, "steps", "Sec. 5.6 uses 6; at 1000 a turn outlasts any mission") = 6.0
    # Turn when safedist (Fig. 5.5.1), the union shape's distance to the border, is at most this.
    safedist_m: Range(-100, 100, "m", "Sec. 5.6 uses 0; a distance to the border within 100 m") = (
        0.0
    )
    turn_end: Literal["overlap", "steps"] = "steps"
    # Beyond the thesis (docs/thesis-notes.md, ch. 5): a floor at the lowest edge, the leader
    # kept leader_margin_m inside, safedist over the union shape's height band, and the end
    # when the lowest lane reaches the side; false is Algorithm 1 and Sec. 5.5 as printed.
    stay_inside: bool = True
    leader_margin_m: Range(
        0, 50, "m", "how far inside the area the leader's reference is kept; 1 m in the files"
    ) = 1.0
    cleanup: bool = False  # after the sweep, the leader flies to each hole left
    # The boustrophedon baseline's altitude: the lowest the bandwidth supports along each
    # lane, that of the mean bandwidth, or z_min (systems/online_planner/baseline.py).
    baseline_altitude: Literal["lane", "mean", "z_min"] = "lane"
    # The coverage raster's cell side; the raster's size is checked by `check_raster`.
    cell_m: Range(
        0.01, 5, "m", "0.25 m in the files; a 1 cm cell already resolves a footprint to 1e-3"
    ) = 0.25

    @model_validator(mode="after")
    def _thresholds(self) -> PlannerConfig:
        if self.l_thr_pct >= self.h_thr_pct:
            raise ValueError(
                f"l_thr_pct: must be < h_thr_pct ({self.h_thr_pct:g}): the overlap band "
                f"[L_thr, H_thr] of Algorithm 1 would be empty, got {self.l_thr_pct:g}"
            )
        return self


class Simulation5(SimulationConfig):
    max_time_s: _same(SimulationConfig, "max_time_s") = 1200.0  # missions of some 100 s


class Area5(AreaConfig):
    """The rectangle shorthand's ch. 5 default: 100 x 60 m (the thesis gives no size)."""

    width_m: _same(AreaConfig, "width_m") = 100.0
    height_m: _same(AreaConfig, "height_m") = 60.0


class Altitude5(AltitudeConfig):
    """Sec. 5.6: z in [6, 15] m."""

    z_min_m: _same(AltitudeConfig, "z_min_m") = 6.0
    z_max_m: _same(AltitudeConfig, "z_max_m") = 15.0


class Camera5(CameraConfig):
    """The ch. 5 camera: its frame's width in pixels too, for the ground sample distance
    (Eq. (3.1)) the coverage metrics report."""

    image_width_px: Range(
        1,
        100_000,
        "px",
        "1920 (a 1080p frame) in the files; 100k px is beyond any camera",
        integer=True,
    ) = 1920


class Swarm5(SwarmConfig):
    n_agents: _same(SwarmConfig, "n_agents") = 3


class Recovery5(RecoveryConfig):
    """Ch. 5 swarms are larger and fly lower than ch. 4's: a follower queued behind another at
    the collision distance sits at an overlap of 1 - 0.4 - 4.4 m / (R_i + R_j) with the leader
    (0.33 at 8 m altitude), inside ch. 4's band [0.35, 0.5], where the leader would stop and
    wait for ever. Hence a lower band and the stall exit (docs/thesis-notes.md)."""

    enter_overlap: _same(RecoveryConfig, "enter_overlap") = 0.25
    exit_overlap: _same(RecoveryConfig, "exit_overlap") = 0.4
    stall_s: _same(RecoveryConfig, "stall_s") = 5.0


class OnlineCoverageScenario(ScenarioBase):
    """Leader-follower swarm with the leader's online coverage planner, thesis ch. 5."""

    kind: Literal["swarm"] = "swarm"
    strategy: Literal["online_planner"] = "online_planner"
    # Every section's ch. 5 defaults are its class's, so a file that sets some keys of a
    # section keeps the ch. 5 values of the others.
    simulation: Simulation5 = Simulation5()
    area: Area5 = Area5()
    bandwidth: BandwidthConfig = BandwidthConfig()
    altitude: Altitude5 = Altitude5()
    camera: Camera5 = Camera5()
    swarm: Swarm5 = Swarm5()
    planner: PlannerConfig = PlannerConfig()
    nmpc: OnlineNmpcConfig = OnlineNmpcConfig()
    recovery: Recovery5 = Recovery5()
    safety: SafetyConfig = SafetyConfig()
    comm: CommConfig = CommConfig()
    plant: PlantConfig = PlantConfig()
    sensors: SensorsConfig = SensorsConfig()
    metrics: MetricsConfig = MetricsConfig()
    output: OutputConfig = OutputConfig()

    @model_validator(mode="after")
    def _physical(self) -> OnlineCoverageScenario:
        check_plant(self.plant)
        check_leader_follower(self)
        check_raster(self)
        check_bandwidth_nodes(self.area, self.bandwidth)  # as ch. 4's
        return self


def raster_margin_m(sc: OnlineCoverageScenario) -> float:
    """m, how far the planner's coverage raster extends beyond the area's bounding box on each
    side: twice the footprint half side at `altitude.z_max_m`, so it holds every footprint near
    the area (0 for the boustrophedon baseline, which builds no planner raster)."""
    if sc.planner.kind == "boustrophedon":
        return 0.0
    tan_half = float(np.tan(np.deg2rad(sc.camera.aperture_deg) / 2))  # as the build's
    return 2 * (sc.altitude.z_max_m * tan_half)


def _cells(width: float, height: float, cell: float) -> int:
    """Cells of a raster of `cell` over width x height (as `CoverageGrid` counts them)."""
    return max(1, math.ceil(width / cell - 1e-9)) * max(1, math.ceil(height / cell - 1e-9))


def _bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB", "EB"):
        if n < 1000 or unit == "EB":
            return f"{n:.3g} {unit}"
        n /= 1000
    raise AssertionError  # pragma: no cover


def _round_up(x: float) -> float:
    """x rounded up to 3 significant digits."""
    unit = 10.0 ** (math.floor(math.log10(x)) - 2)
    return math.ceil(x / unit) * unit


def check_raster(sc: OnlineCoverageScenario) -> None:
    """ValueError naming `planner.cell_m` if the coverage raster would exceed MAX_RASTER_CELLS
    (the baseline's, MAX_BASELINE_CELLS), before anything is allocated; naming the area's key
    (or `altitude.z_max_m`, when the planner raster's margin makes it too large) if no allowed
    cell_m fits."""
    xmin, ymin, xmax, ymax = sc.area.bounds
    margin = raster_margin_m(sc)
    width, height = xmax - xmin + 2 * margin, ymax - ymin + 2 * margin
    cell = sc.planner.cell_m
    cells = _cells(width, height, cell)
    if sc.planner.kind == "boustrophedon":
        limit, per_cell, what = MAX_BASELINE_CELLS, BASELINE_BYTES_PER_CELL, "baseline's raster"
    else:
        limit, per_cell, what = MAX_RASTER_CELLS, RASTER_BYTES_PER_CELL, "coverage raster"
    if cells <= limit:
        return
    least = math.sqrt(width * height / limit)
    while _cells(width, height, least) > limit:
        least *= 1.001
    polygon = sc.area.vertices is not None
    named = "area.vertices" if polygon else "area.width_m x area.height_m"
    grown = (
        f" grown by {margin:.3g} m each side (twice a footprint's half side at "
        f"altitude.z_max_m = {sc.altitude.z_max_m:g} m, camera.aperture_deg = "
        f"{sc.camera.aperture_deg:g})"
        if margin
        else ""
    )
    size = (
        f"the {xmax - xmin:g} x {ymax - ymin:g} m area ({named}){grown} is {cells:.3g} cells "
        f"of planner.cell_m = {cell:g} m ({_bytes(cells * per_cell)}); the {what} may have at "
        f"most {limit:.3g} cells"
    )
    largest = PlannerConfig.model_fields["cell_m"].json_schema_extra["range"][1]
    if least <= largest:
        raise ValueError(f"planner.cell_m: {size} (cell_m >= {_round_up(least):g} m here)")
    if _cells(xmax - xmin, ymax - ymin, largest) <= limit:  # the margin's fault
        raise ValueError(
            f"altitude.z_max_m: {size}, more than even the largest planner.cell_m = "
            f"{largest:g} m gives: lower altitude.z_max_m or narrow camera.aperture_deg"
        )
    raise ValueError(
        f"{'area.vertices' if polygon else 'area.width_m'}: {size}, more than even the largest "
        f"planner.cell_m = {largest:g} m gives: use a smaller area"
    )
