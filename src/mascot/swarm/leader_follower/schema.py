"""The scenario sections of the leader-follower NMPC swarm that ch. 4 and ch. 5 share: the
NMPC and its weights (Table 4.1), the recovery state's thresholds (Sec. 4.3), the safety filter,
the metrics' transient (docs/scenarios.md), and the checks that tie them to the other sections.
"""

from __future__ import annotations

from typing import Literal

from pydantic import model_validator

from mascot.scenarios.schema import Range, _Strict, check_run_length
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
    "Weight",
    "WeightsConfig",
    "check_leader_follower",
]

# A cost weight of Tables 4.1 and 5.1 (0.001 to 15; `mascot tune` searches 1e-4 to 20). Above
# 1000, the collision penalty's scale, the tracking terms would outweigh the exact penalty of
# the collision slack and the QP's Hessian would span more than 1e9 (with w_u = 0.001).
Weight = Range(0, 1000, "", "Tables 4.1, 5.1 use 0.001-15; above 1000 the QP is ill-conditioned")


# A planar speed bound (4.6): 0.7 and 1 m/s in Sec. 4.6 (the ch. 4 study flies the leader at up to
# 0.95 m/s). Below 1 cm/s a swarm covers nothing in any mission, and the steps of a climb or a
# path (distance / speed / T_s) would overflow.
Speed = Range(0.01, 20, "m/s", "Sec. 4.6 uses 0.7-1 m/s; a multirotor cruises below 20 m/s")


class LeaderTrackingWeights(_Strict):
    """J_1,T, Eq. (4.9); Table 4.1 read with its header shift undone (DESIGN.md)."""

    w_p: Weight = 1.5
    w_z: Weight = 5.0
    w_u: Weight = 0.001
    w_du: Weight = 0.001


class FollowerTrackingWeights(_Strict):
    """J_i,T, Eq. (4.10)."""

    w_l: Weight = 0.5
    w_z: Weight = 1.5
    w_u: Weight = 0.001
    w_du: Weight = 0.001


class LeaderRecoveryWeights(_Strict):
    """J_1,S, Eq. (4.16): no path term."""

    w_z: Weight = 0.5
    w_u: Weight = 0.001
    w_du: Weight = 0.001


class FollowerRecoveryWeights(_Strict):
    """J_i,S, Eq. (4.17): no input terms, J_f over the actuation graph."""

    w_l: Weight = 1.5
    w_z: Weight = 1.5
    w_f: Weight = 0.3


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
    levenberg_marquardt: Range(
        0, 100, "", "the ch. 5 files use 0.01; at 100 the plan barely moves from the last one"
    ) = 0.0
    # The horizons fix the QP's size: 3 nc inputs, and constraints on np predicted samples per
    # neighbour. At np = 30, nc = 10 and 20 agents a follower's solve takes up to ~30 ms, within
    # the 0.1 s sample; nc = 50 took 100 s to build and 30 ms a solve for 5 agents.
    np: Range(
        1, 30, "samples", "Sec. 4.6 uses 5; up to 30 the QP solves in real time", integer=True
    ) = 5
    nc: Range(
        1, 10, "samples", "Sec. 4.6 uses 2; up to 10 the QP solves in real time", integer=True
    ) = 2
    r_overlap: Range(
        0,
        0.95,
        "",
        "(4.15): neighbours' footprints overlap by 1 - r; 0.4 in Sec. 4.6",
        open_low=True,
    ) = 0.4
    r_safe_m: Range(
        0.05, 50, "m", "Sec. 4.6 uses 2 m; 5 cm for a palm-sized drone, 50 m for a large one"
    ) = 2.0
    collision_margin_m: Range(0, 10, "m", "a buffer of a few decimetres (0.4 m in the files)") = 0.4
    leader_uxy_max_mps: Speed = 0.7
    follower_uxy_max_mps: Speed = 1.0
    uz_max_mps: Range(
        0.01, 10, "m/s", "Sec. 4.6 uses 0.1 m/s; a multirotor climbs below 10 m/s"
    ) = 0.1
    du_max_mps: Range(
        0.001, 10, "m/s per sample", "Sec. 4.6 uses 0.1; below 1 mm/s per sample nothing moves"
    ) = 0.1
    smooth_eps_m: Range(
        0.001,
        1,
        "m",
        "5 cm in the files; the norm errs by 1.5 eps, and below 1 mm the QP is ill-conditioned",
    ) = 0.05
    collision_penalty: Range(
        1,
        1e6,
        "1/m",
        "1000 in the files, above the weights (exact); above 1e6 the QP is ill-conditioned",
    ) = 1000.0
    weights: WeightsConfig = WeightsConfig()

    @model_validator(mode="after")
    def _horizons(self) -> NmpcConfig:
        if self.nc > self.np:
            raise ValueError(f"nc: must be <= np ({self.np}), got {self.nc}")
        return self


# An overlap of the recovery band (0.25-0.5 in the files): 1 would need two footprints on the
# same spot, which the safety distance forbids; above 0.95 the pair would have to fly within 5 %
# of a frame of each other to leave recovery.
_OVERLAP_WHY = "0.25-0.5 in the files; above 0.95 neighbours must nearly share a frame"
Overlap = Range(0, 0.95, "", _OVERLAP_WHY)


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

    enter_overlap: Overlap = 0.35
    exit_overlap: Range(0, 0.95, "", _OVERLAP_WHY, open_low=True) = 0.5
    stall_s: (
        Range(
            0,
            3600,
            "s",
            "5 s in the ch. 5 files; an hour is longer than any mission",
            open_low=True,
        )
        | None
    ) = None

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
    transient_s: Range(0, 86400, "s", "60 s in the files; no mission lasts a day") = 60.0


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
