"""The ch. 5 scenario: a leader-follower swarm whose leader plans its path online to cover a
convex target area (docs/scenarios.md)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from mascot.scenarios.schema import NonNegative, OutputConfig, Positive, ScenarioBase, _Strict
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
    SimulationConfig,
    SwarmConfig,
)

__all__ = ["OnlineCoverageScenario", "OnlineNmpcConfig", "PlannerConfig", "Weights51"]


class LeaderTracking51(LeaderTrackingWeights):
    """J_1,T with Table 5.1's values (consistent as printed, DESIGN.md)."""

    w_p: NonNegative = 15.0
    w_z: NonNegative = 2.0


class FollowerTracking51(FollowerTrackingWeights):
    """J_i,T, Table 5.1."""

    w_l: NonNegative = 1.5
    w_z: NonNegative = 3.0


class LeaderRecovery51(LeaderRecoveryWeights):
    """J_1,S, Table 5.1."""

    w_z: NonNegative = 2.0


class FollowerRecovery51(FollowerRecoveryWeights):
    """J_i,S, Table 5.1."""

    w_l: NonNegative = 3.0
    w_z: NonNegative = 3.0
    w_f: NonNegative = 1.0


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

    du_max_mps: Positive | None = None  # None: no (4.7) constraint, as in the thesis
    weights: Weights51 = Weights51()


class PlannerConfig(_Strict):
    """The leader's online planner, Sec. 5.3 (Algorithm 1) and 5.5 (values of Sec. 5.6);
    `kind = "boustrophedon"` flies the fixed-altitude lawnmower baseline instead."""

    kind: Literal["online", "boustrophedon"] = "online"
    dx_max_m: Positive = 0.1  # maximum reference step along x per sample
    dy_max_m: Positive = 0.1  # and along y
    l_thr_pct: Annotated[float, Field(ge=0, lt=100)] = 20.0  # L_thr, overlap percent
    h_thr_pct: Annotated[float, Field(gt=0, le=100)] = 60.0  # H_thr
    gamma: Positive = 15.0  # turning steps per metre of union-shape height, Eq. (5.6)
    rho: NonNegative = 6.0  # extra turning steps for sloped borders, Eq. (5.6)
    safedist_m: float = 0.0  # turn when safedist (Fig. 5.5.1) is at most this
    turn_end: Literal["overlap", "steps"] = "overlap"
    cell_m: Annotated[float, Field(gt=0, le=5)] = 0.25  # coverage raster's cell side

    @model_validator(mode="after")
    def _thresholds(self) -> PlannerConfig:
        if self.l_thr_pct >= self.h_thr_pct:
            raise ValueError(
                f"l_thr_pct: must be < h_thr_pct ({self.h_thr_pct:g}): the overlap band "
                f"[L_thr, H_thr] of Algorithm 1 would be empty, got {self.l_thr_pct:g}"
            )
        return self


class Simulation5(SimulationConfig):
    max_time_s: Positive = 1200.0  # missions of several hundred seconds


class Area5(AreaConfig):
    """The rectangle shorthand's ch. 5 default: 100 x 60 m (the thesis gives no size)."""

    width_m: Positive = 100.0
    height_m: Positive = 60.0


class Altitude5(AltitudeConfig):
    """Sec. 5.6: z in [6, 15] m."""

    z_min_m: Positive = 6.0
    z_max_m: Positive = 15.0


class Swarm5(SwarmConfig):
    n_agents: Annotated[int, Field(ge=2, le=20)] = 3


class Recovery5(RecoveryConfig):
    """Ch. 5 swarms are larger and fly lower than ch. 4's: a follower queued behind another at
    the collision distance sits at an overlap of 1 - 0.4 - 4.4 m / (R_i + R_j) with the leader
    (0.33 at 8 m altitude), inside ch. 4's band [0.35, 0.5], where the leader would stop and
    wait for ever. Hence a lower band and the stall exit (docs/thesis-notes.md)."""

    enter_overlap: Annotated[float, Field(ge=0, lt=1)] = 0.25
    exit_overlap: Annotated[float, Field(gt=0, lt=1)] = 0.4
    stall_s: Positive | None = 5.0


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
    camera: CameraConfig = CameraConfig()
    swarm: Swarm5 = Swarm5()
    planner: PlannerConfig = PlannerConfig()
    nmpc: OnlineNmpcConfig = OnlineNmpcConfig()
    recovery: Recovery5 = Recovery5()
    safety: SafetyConfig = SafetyConfig()
    comm: CommConfig = CommConfig()
    plant: PlantConfig = PlantConfig()
    metrics: MetricsConfig = MetricsConfig()
    output: OutputConfig = OutputConfig()

    @model_validator(mode="after")
    def _physical(self) -> OnlineCoverageScenario:
        check_leader_follower(self)
        return self
