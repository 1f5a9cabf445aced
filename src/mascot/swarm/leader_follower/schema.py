"""The scenario sections of the leader-follower NMPC swarm that ch. 4 and ch. 5 share: the
NMPC and its weights (Table 4.1), the recovery state's thresholds (Sec. 4.3), the safety filter,
the metrics' transient (docs/scenarios.md), and the checks that tie them to the other sections.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from mascot.scenarios.schema import NonNegative, Positive, _Strict, check_run_length
from mascot.swarm.schema import check_sample_time

__all__ = [
    "FollowerRecoveryWeights",
    "FollowerTrackingWeights",
    "LeaderRecoveryWeights",
    "LeaderTrackingWeights",
    "MetricsConfig",
    "NmpcConfig",
    "RecoveryConfig",
    "SafetyConfig",
    "WeightsConfig",
    "check_leader_follower",
]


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
    backend: Literal["rti", "exact", "acados"] = "rti"
    # The rti backend's QP solver. piqp by default: the published ch. 4/5 numbers were made
    # with it (DAQP is the ch. 6 default; see docs/thesis-notes.md on the two).
    qp_solver: Literal["piqp", "daqp"] = "piqp"
    # The real-time iteration's proximal damping lambda (controllers.nmpc.RtiSolver): 0 in
    # ch. 4, whose rate bound (4.7) damps it; ch. 5 (no rate bound) sets it in its files.
    levenberg_marquardt: Annotated[float, Field(ge=0, le=100)] = 0.0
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

    `stall_s` (beyond the thesis; None: off) also ends a recovery once every overlap has stayed
    at or above `enter_overlap` for that long: a follower held off by others at the collision
    distance can rest inside the hysteresis band, and the leader would wait for ever.
    """

    enter_overlap: Annotated[float, Field(ge=0, lt=1)] = 0.35
    exit_overlap: Annotated[float, Field(gt=0, lt=1)] = 0.5
    stall_s: Positive | None = None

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


def check_leader_follower(sc) -> None:
    """The checks every leader-follower scenario needs beyond its sections (ValueError naming
    the key): the start altitude within the bounds, followers at least as fast as the leader,
    a sample time that keeps agents from passing each other, a run that fits the trace."""
    nm = sc.nmpc
    sc.altitude.check_start(sc.swarm.initial_altitude_m, "swarm.initial_altitude_m")
    if nm.leader_uxy_max_mps > nm.follower_uxy_max_mps:
        raise ValueError(
            f"nmpc.leader_uxy_max_mps: must be <= nmpc.follower_uxy_max_mps "
            f"({nm.follower_uxy_max_mps:g}): followers slower than the leader cannot keep "
            f"their overlap with it, got {nm.leader_uxy_max_mps:g}"
        )
    check_sample_time(
        sc.simulation.ts_s, nm.follower_uxy_max_mps, 2 * nm.r_safe_m, "nmpc.follower_uxy_max_mps"
    )
    check_run_length(sc.simulation.max_time_s, sc.simulation.ts_s, sc.swarm.n_agents)
