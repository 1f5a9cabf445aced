"""Scenario files of the event-triggered DMPC swarm (thesis ch. 6): `kind = "swarm"`,
`strategy = "et_dmpc"`. Every key is documented in docs/scenarios.md.

The three experiments of Sec. 6.6.3 are three settings of the same keys: A `nmpc.cost =
"bandwidth_aware"` with `formation.spacing = "fov"` on the lawnmower; B `"standard"` and
`"fixed"` on the same lawnmower; C `"standard"` on the figure-eight at 1 m/s.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from mascot.scenarios.schema import OutputConfig, Range, ScenarioBase, _Strict
from mascot.swarm.schema import (
    AreaConfig,
    CommConfig,
    PlantConfig,
    SensorsConfig,
    check_plant,
    check_sample_time,
)

__all__ = [
    "EtCommConfig",
    "EtDmpcScenario",
    "FigureEightPath",
    "FormationConfig",
    "HotspotConfig",
    "LawnmowerPath",
]

# The ranges of the keys (docs/scenarios.md states each beside its key). They hold every value
# of the shipped files, the tests and Table 6.2, one or two orders of magnitude around them,
# and nothing the simulation cannot hold (an overflow, a huge path or trace, a NaN).
_ALTITUDE_WHY = "Table 6.2's band is 0.5-5 m; drones fly below 120 m above ground (EU, US rules)"
Altitude = Range(0, 120, "m", _ALTITUDE_WHY, open_low=True)
Coordinate = Range(-1e4, 1e4, "m", "within 10 km of the origin; ch. 6's area is 20 x 20 m")
Side = Range(1, 1e4, "m", "ch. 6's area is 20 x 20 m; a swarm's field of at most 10 km")
Speed = Range(0.001, 20, "m/s", "Table 6.2: 0.7 and 1 m/s; a small multirotor flies below 20 m/s")
Bitrate = Range(
    0,
    1000,
    "Mbit/s",
    "Sec. 6.4's scaled unit, 0.15-1.15 here; a drone's video link is below 1 Gbit/s",
    open_low=True,
)
Weight = Range(0, 1e6, "", "Table 6.2's weights are 1 to 1000; above 1e6 the QP is ill-conditioned")
# A plan is at most 50 steps long (nmpc.horizon): one delayed longer than twice that (10 s at
# Table 6.2's 10 Hz) arrives far past its end, and the receiver only ever holds its end point.
MAX_DELAY_STEPS = 100
# One RK4 step of v' = -v / tau damps v only while ts / tau < 2.785 (its stability interval).
RK4_STABLE = 2.78


class EtSimulation(_Strict):
    ts_s: Range(0.001, 1, "s", "Table 6.2: 0.1 s; an NMPC loop from 1 kHz to 1 Hz") = 0.1
    # Flown after the leader's reference has stopped.
    settle_s: Range(0, 3600, "s", "2 s here; an hour outlasts a small drone's battery") = 2.0


class EtArea(AreaConfig):
    """The area to cover, m: the polygon `vertices`, or the rectangle shorthand [0, width] x
    [0, height] (ch. 6's defaults: 20 x 20 m). Validation as for `AreaConfig`."""

    width_m: Side = 20.0
    height_m: Side = 20.0
    vertices: list[tuple[Coordinate, Coordinate]] | None = None


class EtSwarm(_Strict):
    n_agents: Range(
        2, 128, "", "Sec. 6.6 flies 3-8 drones, the scalability study 64", integer=True
    ) = 5
    initial_altitude_m: Altitude = 2.5
    # Each coordinate of each agent starts uniformly within +-jitter of its nominal formation
    # slot (Sec. 6.6.3), redrawn until every pair starts at least nmpc.d_safe_m apart.
    initial_jitter_m: Range(
        0, 100, "m", "Sec. 6.6.3 starts within +-1 m of the slots; 100 m is no formation left"
    ) = 1.0
    # Every pair starts at least nmpc.d_safe_m + this apart (a start at d_safe itself leaves the
    # controller no room for the first step's mismatch).
    start_margin_m: Range(0, 10, "m", "a few cm to a drone's size; 10 m is no formation left") = 0.1


class FormationConfig(_Strict):
    """Followers on a line through the leader, across the lanes (y), alternating sides.

    spacing "fixed": `spacing_m` apart; "fov": d_fov(z) = 2 z tan(fov/2) (1 - overlap/100)
    at the leader's altitude (experiment A), never below `spacing_m`. feedforward: every
    agent's velocity and input references along the horizon are its position reference's
    rate (the leader's path; a follower's from the leader's broadcast plan), not 0.
    """

    spacing: Literal["fixed", "fov"] = "fixed"
    feedforward: bool = True
    spacing_m: Range(
        0, 100, "m", "2.5 m here; a camera swarm's footprints at most 100 m apart", open_low=True
    ) = 2.5
    fov_deg: Range(
        0,
        170,
        "deg",
        "45 deg here; a fisheye sees below 170 deg, and d_fov diverges at 180",
        open_low=True,
    ) = 45.0
    overlap_pct: Range(
        0, 95, "%", "20 % here, 60-80 % in photogrammetry; at 100 % the footprints coincide"
    ) = 20.0


class LawnmowerPath(_Strict):
    """Lanes along x across the area, `lane_spacing_m` apart, the first `margin_m` above its
    lowest point; each lane the chord of the area shrunk by `margin_m` above and below
    (`planners.trajectories.lawnmower_lanes`); corners rounded with `corner_radius_m`."""

    kind: Literal["lawnmower"] = "lawnmower"
    lane_spacing_m: Range(0.1, 1000, "m", "5 m here; a footprint's width, 10 cm to 1 km") = 5.0
    margin_m: Range(0, 1000, "m", "5 m here; at most 1 km in from the edges") = 5.0
    corner_radius_m: Range(0, 1000, "m", "2 m here; at most 1 km (and half a lane change)") = 2.0
    speed_mps: Speed = 0.7  # v_max^L, Table 6.2
    altitude_m: Altitude = 2.5  # the leader's reference altitude (standard cost)


class FigureEightPath(_Strict):
    """The 3D figure-eight of experiment C: x = c_x + a sin(w t), y = c_y + a/2 sin(2 w t),
    z = altitude + a_z sin(w t), with w set so the peak planar speed is `speed_mps`."""

    kind: Literal["figure_eight"] = "figure_eight"
    half_width_m: Range(0.1, 1000, "m", "8 m here; a figure-eight 0.2 m to 2 km wide") = 8.0
    z_amplitude_m: Range(0, 120, "m", "1 m here; " + _ALTITUDE_WHY) = 1.0
    altitude_m: Altitude = 2.5
    laps: Range(0.001, 100, "", "1 lap (71 s) here; 0.001 is a test's short run") = 1.0
    speed_mps: Speed = 1.0


class HotspotConfig(_Strict):
    """One hotspot of Eq. (6.6)."""

    x_m: Coordinate
    y_m: Coordinate
    peak: Bitrate
    sigma_m: Range(0.01, 1e4, "m", "3 and 4 m here; a hotspot 1 cm to 10 km wide")


class EtBandwidth(_Strict):
    """b(p) of Eq. (6.6) in the scaled-down unit of Sec. 6.4 (read as Mbit/s), and the map
    (4.19) to the reference altitude H(b) over [z_min_m, z_max_m] (Table 6.2)."""

    base: Bitrate = 0.15
    hotspots: list[HotspotConfig] = [
        HotspotConfig(x_m=5.0, y_m=15.0, peak=1.0, sigma_m=4.0),
        HotspotConfig(x_m=16.0, y_m=4.0, peak=0.8, sigma_m=3.0),
    ]
    b_min: Bitrate = 0.15
    b_max: Bitrate = 1.0
    z_min_m: Altitude = 0.5
    z_max_m: Altitude = 5.0

    @model_validator(mode="after")
    def _ranges(self) -> EtBandwidth:
        if self.b_max <= self.b_min:
            raise ValueError(f"b_max: must be > b_min ({self.b_min:g}), got {self.b_max:g}")
        if self.z_max_m <= self.z_min_m:
            raise ValueError(f"z_max_m: must be > z_min_m ({self.z_min_m:g}), got {self.z_max_m:g}")
        return self


class EtWeights(_Strict):
    """Table 6.2: (6.9) for experiments B, C; w_xy, w_z, w_cov, w_bw the extra ones of (6.10)
    (experiment A, which keeps q_v, r, s, gamma_e)."""

    q_p: Weight = 5.0
    q_v: Weight = 2.0
    r: Range(1e-6, 1e6, "", "Table 6.2: 1; R > 0 keeps the QP strictly convex") = 1.0
    s: Weight = 5.0
    gamma_e: Weight = 5.0
    w_xy: Weight = 10.0
    w_z: Weight = 2.0
    w_cov: Weight = 5.0
    w_bw: Weight = 1000.0


class EtNmpc(_Strict):
    backend: Literal["rti", "exact", "acados"] = "rti"
    qp_solver: Literal["daqp", "piqp"] = "daqp"  # the rti backend's QP solver
    cost: Literal["standard", "bandwidth_aware"] = "standard"
    # Measured: at 50 steps one agent's problem with 127 neighbours takes 35 s and 0.7 GB to
    # build (the agents share it), at 100 steps with 4 neighbours already 38 s and 0.7 GB.
    horizon: Range(
        1,
        50,
        "steps",
        "Table 6.2: 20; a 50-step problem takes 35 s and 0.7 GB to build",
        integer=True,
    ) = 20
    tau_s: Range(0.01, 10, "s", "Table 6.2: 0.3 s; a drone's velocity loop, 10 ms to 10 s") = 0.3
    v_max_mps: Speed = 1.0
    z_min_m: Altitude = 0.5
    z_max_m: Altitude = 5.0
    d_safe_m: Range(0.1, 100, "m", "Table 6.2: 2 m; 10 cm drones touch closer than 0.1 m") = 2.0
    alpha: Range(0, 10, "", "Table 6.2: 0.5") = 0.5  # (6.17)
    scale_l_m: Range(0, 100, "m", "Table 6.2: 0.5 m") = 0.5  # L of (6.17)
    # alpha_b of (6.11), in the bandwidth unit per m^2.
    alpha_b: Range(
        0, 10, "", "Table 6.2: 0.05 per m^2; at 10 the shipped field holds drones below 0.35 m"
    ) = 0.05
    collision_l1: Range(
        0, 1e6, "", "1000 here; above 1e6 the QP is ill-conditioned", open_low=True
    ) = 1000.0  # per m^2 of slack, (6.12)
    collision_l2: Range(
        0, 1e6, "", "1000 here; above 1e6 the QP is ill-conditioned", open_low=True
    ) = 1000.0  # per m^4
    # Stage 1 planned against each neighbour's reachable set at k + 1 (d_min + its radius)
    # instead of its assumed plan: two new plans cannot close in past d_min in one step.
    reachable_set: bool = True
    weights: EtWeights = EtWeights()

    @model_validator(mode="after")
    def _altitudes(self) -> EtNmpc:
        if self.z_max_m <= self.z_min_m:
            raise ValueError(f"z_max_m: must be > z_min_m ({self.z_min_m:g}), got {self.z_max_m:g}")
        return self


class EtCommConfig(CommConfig):
    """When each agent broadcasts its plan (Sec. 6.5.3), and the channel between them.

    protocol "event": rule (6.16) with `epsilon` and `t_max`, on the deviation (6.15) normalised
    by the assumed positions ("absolute", as printed) or by their offsets from the agent's
    position ("relative": independent of the frame's origin); "periodic": every `period`
    steps; "time": every step. loss, delay_steps, jitter_steps: the channel, as in every swarm
    (`mascot.swarm.schema.CommConfig`). radius_m: plan around only the agents within this
    distance (None: everyone, Sec. 6.3).
    """

    protocol: Literal["event", "periodic", "time"] = "event"
    deviation: Literal["absolute", "relative"] = "relative"
    padding: Literal["hold", "extrapolate"] = "extrapolate"
    epsilon: Range(0, 0.99, "", "(6.16)'s threshold is below 1; Table 6.3 sweeps 0 to 0.3") = 0.05
    t_max: Range(
        1, 1000, "steps", "Table 6.2: 20 steps (2 s); at most 100 s at 10 Hz", integer=True
    ) = 20
    delta: Range(1e-12, 1, "m", "Table 6.2: 1e-6; a regulariser far below the plans' size") = 1e-6
    period: Range(1, 1000, "steps", "the study broadcasts every 5-20 steps", integer=True) = 10
    radius_m: (
        Range(0, 1e4, "m", "the scalability study uses 6 m; at most 10 km", open_low=True) | None
    ) = None

    @model_validator(mode="after")
    def _channel(self) -> EtCommConfig:
        # Beyond the shared channel's own bound: a ch. 6 plan is nmpc.horizon <= 50 steps
        # long, and one delayed more than MAX_DELAY_STEPS arrives far past its end.
        for key in ("delay_steps", "jitter_steps"):
            steps = getattr(self, key)
            if steps > MAX_DELAY_STEPS:
                raise ValueError(
                    f"comm.{key}: must be in [0, {MAX_DELAY_STEPS}] steps (10 s at Table 6.2's "
                    "10 Hz, twice the longest plan, nmpc.horizon = 50: one delayed longer "
                    f"arrives far past its end) (got {steps})"
                )
        return self


class EtDmpcScenario(ScenarioBase):
    """Event-triggered distributed MPC of a leader-follower swarm, thesis ch. 6."""

    kind: Literal["swarm"] = "swarm"
    strategy: Literal["et_dmpc"] = "et_dmpc"
    simulation: EtSimulation = EtSimulation()
    area: EtArea = EtArea()
    swarm: EtSwarm = EtSwarm()
    formation: FormationConfig = FormationConfig()
    path: Annotated[LawnmowerPath | FigureEightPath, Field(discriminator="kind")] = LawnmowerPath()
    bandwidth: EtBandwidth = EtBandwidth()
    nmpc: EtNmpc = EtNmpc()
    comm: EtCommConfig = EtCommConfig()
    plant: PlantConfig = PlantConfig()
    sensors: SensorsConfig = SensorsConfig()
    output: OutputConfig = OutputConfig()

    @model_validator(mode="after")
    def _physical(self) -> EtDmpcScenario:
        check_plant(self.plant)
        nm = self.nmpc
        if self.path.speed_mps > nm.v_max_mps:
            raise ValueError(
                f"path.speed_mps: must be <= nmpc.v_max_mps ({nm.v_max_mps:g}): the leader "
                f"cannot keep up with a faster reference, got {self.path.speed_mps:g}"
            )
        if not nm.z_min_m <= self.swarm.initial_altitude_m <= nm.z_max_m:
            raise ValueError(
                f"swarm.initial_altitude_m: must be within [nmpc.z_min_m, nmpc.z_max_m] = "
                f"[{nm.z_min_m:g}, {nm.z_max_m:g}], got {self.swarm.initial_altitude_m:g}"
            )
        ts = self.simulation.ts_s
        if ts >= RK4_STABLE * nm.tau_s:
            raise ValueError(
                f"nmpc.tau_s: the RK4 step (6.4) of the velocity lag is unstable unless "
                f"simulation.ts_s < {RK4_STABLE:g} tau_s (the plant's velocity would grow "
                f"without bound); at ts_s = {ts:g} s use tau_s > {ts / RK4_STABLE:.3g} s, "
                f"got {nm.tau_s:g}"
            )
        try:
            check_sample_time(ts, nm.v_max_mps, nm.d_safe_m, "nmpc.v_max_mps")
        except ValueError as exc:
            raise ValueError(str(exc).replace("the safety distance", "nmpc.d_safe_m =")) from None
        if self.output.animate:
            raise ValueError("output.animate: ch. 6 runs have no animation; use false")
        if self.formation.spacing_m <= nm.d_safe_m:
            raise ValueError(
                f"formation.spacing_m: must be > nmpc.d_safe_m ({nm.d_safe_m:g}): a formation "
                f"tighter than the safety distance fights it, got {self.formation.spacing_m:g}"
            )
        return self
