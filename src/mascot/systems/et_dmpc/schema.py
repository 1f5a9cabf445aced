"""Scenario files of the event-triggered DMPC swarm (thesis ch. 6): `kind = "swarm"`,
`strategy = "et_dmpc"`. Every key is documented in docs/scenarios.md.

The three experiments of Sec. 6.6.3 are three settings of the same keys: A `nmpc.cost =
"bandwidth_aware"` with `formation.spacing = "fov"` on the lawnmower; B `"standard"` and
`"fixed"` on the same lawnmower; C `"standard"` on the figure-eight at 1 m/s.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from mascot.scenarios.schema import NonNegative, OutputConfig, Positive, ScenarioBase, _Strict
from mascot.swarm.schema import AreaConfig, CommConfig, PlantConfig

__all__ = [
    "EtCommConfig",
    "EtDmpcScenario",
    "FigureEightPath",
    "FormationConfig",
    "HotspotConfig",
    "LawnmowerPath",
]


class EtSimulation(_Strict):
    ts_s: Positive = 0.1
    settle_s: NonNegative = 2.0  # flown after the leader's reference has stopped


class EtArea(AreaConfig):
    """The area to cover, m: the polygon `vertices`, or the rectangle shorthand [0, width] x
    [0, height] (ch. 6's defaults: 20 x 20 m). Validation as for `AreaConfig`."""

    width_m: Positive = 20.0
    height_m: Positive = 20.0


class EtSwarm(_Strict):
    n_agents: Annotated[int, Field(ge=2, le=128)] = 5
    initial_altitude_m: Positive = 2.5
    # Each coordinate of each agent starts uniformly within +-jitter of its nominal formation
    # slot (Sec. 6.6.3), redrawn until every pair starts at least nmpc.d_safe_m apart.
    initial_jitter_m: NonNegative = 1.0


class FormationConfig(_Strict):
    """Followers on a line through the leader, across the lanes (y), alternating sides.

    spacing "fixed": `spacing_m` apart; "fov": d_fov(z) = 2 z tan(fov/2) (1 - overlap/100)
    at the leader's altitude (experiment A), never below `spacing_m`.
    """

    spacing: Literal["fixed", "fov"] = "fixed"
    spacing_m: Positive = 2.5
    fov_deg: Annotated[float, Field(gt=0, lt=180)] = 45.0
    overlap_pct: Annotated[float, Field(ge=0, lt=100)] = 20.0


class LawnmowerPath(_Strict):
    """Lanes along x across the area, `lane_spacing_m` apart, the first `margin_m` above its
    lowest point; each lane the chord of the area shrunk by `margin_m` above and below
    (`planners.trajectories.lawnmower_lanes`); corners rounded with `corner_radius_m`."""

    kind: Literal["lawnmower"] = "lawnmower"
    lane_spacing_m: Positive = 10.0
    margin_m: NonNegative = 5.0
    corner_radius_m: NonNegative = 2.0
    speed_mps: Positive = 0.7  # v_max^L, Table 6.2
    altitude_m: Positive = 2.5  # the leader's reference altitude (standard cost)


class FigureEightPath(_Strict):
    """The 3D figure-eight of experiment C: x = c_x + a sin(w t), y = c_y + a/2 sin(2 w t),
    z = altitude + a_z sin(w t), with w set so the peak planar speed is `speed_mps`."""

    kind: Literal["figure_eight"] = "figure_eight"
    half_width_m: Positive = 8.0
    z_amplitude_m: NonNegative = 1.0
    altitude_m: Positive = 2.5
    laps: Positive = 1.0
    speed_mps: Positive = 1.0


class HotspotConfig(_Strict):
    """One hotspot of Eq. (6.6)."""

    x_m: float
    y_m: float
    peak: Positive
    sigma_m: Positive


class EtBandwidth(_Strict):
    """b(p) of Eq. (6.6) in the scaled-down unit of Sec. 6.4 (read as Mbit/s), and the map
    (4.19) to the reference altitude H(b) over [z_min_m, z_max_m] (Table 6.2)."""

    base: Positive = 0.15
    hotspots: list[HotspotConfig] = [
        HotspotConfig(x_m=5.0, y_m=15.0, peak=1.0, sigma_m=4.0),
        HotspotConfig(x_m=16.0, y_m=4.0, peak=0.8, sigma_m=3.0),
    ]
    b_min: Positive = 0.15
    b_max: Positive = 1.0
    z_min_m: Positive = 0.5
    z_max_m: Positive = 5.0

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

    q_p: NonNegative = 5.0
    q_v: NonNegative = 2.0
    r: Positive = 1.0
    s: NonNegative = 5.0
    gamma_e: NonNegative = 5.0
    w_xy: NonNegative = 10.0
    w_z: NonNegative = 2.0
    w_cov: NonNegative = 5.0
    w_bw: NonNegative = 1000.0


class EtNmpc(_Strict):
    backend: Literal["rti", "exact", "acados"] = "rti"
    qp_solver: Literal["daqp", "piqp"] = "daqp"  # the rti backend's QP solver
    cost: Literal["standard", "bandwidth_aware"] = "standard"
    horizon: Annotated[int, Field(ge=1, le=100)] = 20
    tau_s: Positive = 0.3
    v_max_mps: Positive = 1.0
    z_min_m: Positive = 0.5
    z_max_m: Positive = 5.0
    d_safe_m: Positive = 2.0
    alpha: NonNegative = 0.5  # (6.17)
    scale_l_m: NonNegative = 0.5  # L of (6.17)
    alpha_b: NonNegative = 0.05  # (6.11)
    collision_l1: Positive = 1000.0  # per m^2 of slack, (6.12)
    collision_l2: Positive = 1000.0  # per m^4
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
    padding: Literal["hold", "extrapolate"] = "hold"
    epsilon: Annotated[float, Field(ge=0, lt=1)] = 0.05
    t_max: Annotated[int, Field(ge=1)] = 20
    delta: Positive = 1e-6
    period: Annotated[int, Field(ge=1)] = 10
    radius_m: Positive | None = None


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
    output: OutputConfig = OutputConfig()

    @model_validator(mode="after")
    def _physical(self) -> EtDmpcScenario:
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
        if self.output.animate:
            raise ValueError("output.animate: ch. 6 runs have no animation; use false")
        if self.formation.spacing_m <= nm.d_safe_m:
            raise ValueError(
                f"formation.spacing_m: must be > nmpc.d_safe_m ({nm.d_safe_m:g}): a formation "
                f"tighter than the safety distance fights it, got {self.formation.spacing_m:g}"
            )
        return self
