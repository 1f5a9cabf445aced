"""Wiring of a ch. 6 scenario: the leader's reference, the formation, the initial states, one
NMPC agent per drone on the velocity-lag model (6.1)-(6.4) (the same object for every
controller's prediction and the plant), the hotspot field (6.6) as the sensors, the channel;
every check that needs more than the schema; and the result of a run's trace.

The run lasts the leader's reference plus a settling time; the trace records every agent's
broadcasts, deviations and solve times, and the formation targets p_1 + delta_i (6.5) from the
true leader position for the RMSE of Sec. 6.6.4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mascot.controllers.formation_dmpc import DmpcSettings, dmpc_ocp
from mascot.controllers.mpc import Mpc, require_backend
from mascot.environment.bandwidth import HotspotField
from mascot.errors import ConfigError
from mascot.models.dynamics import VelocityLag
from mascot.planners.trajectories import FigureEight, PathAtSpeed, Trajectory, lawnmower_path
from mascot.runtime.executor import ExecutorTrace
from mascot.scenarios.schema import MAX_AGENT_STEPS, MAX_STEPS
from mascot.swarm.altitude import AltitudeMap
from mascot.swarm.mission import Mission
from mascot.swarm.world import build_plant, build_sensors, build_transport
from mascot.systems.et_dmpc.agents import DmpcAgent, TriggerConfig
from mascot.systems.et_dmpc.result import EtDmpcResult
from mascot.systems.et_dmpc.schema import EtDmpcScenario, FigureEightPath

__all__ = [
    "Formation",
    "build_mission",
    "check_scenario",
    "et_dmpc_result",
    "initial_states",
    "leader_reference",
    "model",
]

# Draws of one agent's initial jitter before giving up on a start d_safe from the others.
_START_DRAWS = 10_000
# Neighbour slots of a pruned agent's NMPC (comm.radius_m set): its problem size.
PRUNED_SLOTS = 8
# The lawnmower is sampled every 5 cm, with 200 points per rounded corner
# (`planners.paths.road_path`), and every sample is checked against the area: at most this
# many samples (50 km of lanes, about 0.3 GB and 8 s to build).
MAX_PATH_SAMPLES = 1_000_000
_SAMPLE_M, _CORNER_SAMPLES, _SAMPLE_BYTES = 0.05, 200, 300  # m, samples, B (measured)


@dataclass(frozen=True)
class Formation:
    """Followers on a line through the leader along y, in slots +1, -1, +2, -2, ...;
    spacing fixed, or d_fov(z) = 2 z tan(fov/2) (1 - overlap/100) at the leader's altitude z
    and never below `spacing_m` (Sec. 6.6.3)."""

    n_agents: int
    spacing_m: float
    fov: bool = False
    tan_half: float = 0.0
    overlap: float = 0.0

    def slot(self, i: int) -> int:
        return 0 if i == 0 else (i + 1) // 2 * (1 if i % 2 else -1)

    def spacing(self, z: np.ndarray) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        if not self.fov:
            return np.full(z.shape, self.spacing_m)
        return np.maximum(self.spacing_m, 2.0 * z * self.tan_half * (1.0 - self.overlap / 100))

    def offset(self, i: int, z: np.ndarray) -> np.ndarray:
        """delta_i (len(z), 3) m at leader altitudes z."""
        out = np.zeros((len(np.atleast_1d(z)), 3))
        out[:, 1] = self.slot(i) * self.spacing(np.atleast_1d(z))
        return out


def formation(sc: EtDmpcScenario) -> Formation:
    f = sc.formation
    return Formation(
        n_agents=sc.swarm.n_agents,
        spacing_m=f.spacing_m,
        fov=f.spacing == "fov",
        tan_half=float(np.tan(np.radians(f.fov_deg) / 2)),
        overlap=f.overlap_pct,
    )


def leader_reference(sc: EtDmpcScenario) -> Trajectory:
    """The figure-eight centred on the area's bounding box, or the lawnmower over the area
    (ConfigError naming `area.vertices` if its lanes do not fit the polygon)."""
    p = sc.path
    if isinstance(p, FigureEightPath):
        xmin, ymin, xmax, ymax = sc.area.bounds
        return FigureEight(
            centre=(xmin + (xmax - xmin) / 2, ymin + (ymax - ymin) / 2),
            half_width=p.half_width_m,
            altitude=p.altitude_m,
            z_amplitude=p.z_amplitude_m,
            laps=p.laps,
            speed=p.speed_mps,
        )
    try:
        path = lawnmower_path(
            vertices=sc.area.vertices_array,
            lane_spacing=p.lane_spacing_m,
            margin=p.margin_m,
            corner_radius=p.corner_radius_m,
        )
    except ValueError as exc:
        raise ConfigError(f"area.vertices: {exc}") from None
    return PathAtSpeed(path=path, speed=p.speed_mps, altitude=p.altitude_m)


def mission_steps(sc: EtDmpcScenario, reference: Trajectory) -> int:
    """Control steps (at least one): the leader's reference, then `simulation.settle_s`."""
    seconds = reference.duration_s + sc.simulation.settle_s
    return max(1, int(np.ceil(seconds / sc.simulation.ts_s - 1e-9)))


def lawnmower_samples(sc: EtDmpcScenario, lane_spacing_m: float) -> tuple[int, float]:
    """(lanes, samples): an upper bound of the lawnmower's size at `lane_spacing_m` from the
    area's bounding box, before anything is built (each lane the box's width, one lane change
    and two rounded corners)."""
    xmin, ymin, xmax, ymax = sc.area.bounds
    free = ymax - ymin - 2 * sc.path.margin_m
    lanes = int(free // lane_spacing_m) + 1 if free >= 0 else 1
    per_lane = (xmax - xmin + lane_spacing_m) / _SAMPLE_M + 2 * _CORNER_SAMPLES
    return lanes, lanes * per_lane


def check_path_size(sc: EtDmpcScenario) -> None:
    """ConfigError naming `path.lane_spacing_m` if the lawnmower could have more than
    MAX_PATH_SAMPLES samples; counted from the area's bounding box before any is made."""
    p = sc.path
    if isinstance(p, FigureEightPath):
        return  # a formula of time, nothing sampled
    lanes, samples = lawnmower_samples(sc, p.lane_spacing_m)
    if samples <= MAX_PATH_SAMPLES:
        return
    xmin, ymin, xmax, ymax = sc.area.bounds
    free = ymax - ymin - 2 * p.margin_m
    hint = "; use a smaller area"
    most = int(MAX_PATH_SAMPLES // ((xmax - xmin) / _SAMPLE_M + 2 * _CORNER_SAMPLES)) + 1
    for fewer in range(min(lanes - 1, most), 1, -1):  # the closest lane spacing that fits
        spacing = float(f"{free / (fewer - 1) * 1.001:.3g}")
        if lawnmower_samples(sc, spacing)[1] <= MAX_PATH_SAMPLES:
            hint = f" (path.lane_spacing_m >= {spacing:g} m here)"
            break
    raise ConfigError(
        f"path.lane_spacing_m: a lawnmower of {lanes:,} lanes {p.lane_spacing_m:g} m apart over "
        f"a {xmax - xmin:g} x {ymax - ymin:g} m area is up to "
        f"{samples * _SAMPLE_M / 1e3:,.0f} km of path, {samples:.2g} samples at "
        f"{_SAMPLE_M * 100:g} cm (about {samples * _SAMPLE_BYTES / 1e9:.2g} GB to build and "
        f"check); at most {MAX_PATH_SAMPLES:,} samples{hint}"
    )


def initial_states(sc: EtDmpcScenario, reference: Trajectory) -> np.ndarray:
    """(N, 6) at rest: the nominal formation at the leader's reference's start, each coordinate
    jittered uniformly within +-swarm.initial_jitter_m (seeded by `seed`); agent by agent, a
    draw closer than nmpc.d_safe_m + swarm.start_margin_m to an agent already placed is
    redrawn. Altitudes are clipped into the NMPC's band."""
    n, form = sc.swarm.n_agents, formation(sc)
    start = reference.positions(np.zeros(1))[0]
    start[2] = sc.swarm.initial_altitude_m
    nominal = np.array([start + form.offset(i, np.array([start[2]]))[0] for i in range(n)])
    rng = np.random.default_rng(sc.seed)
    jitter, apart = sc.swarm.initial_jitter_m, sc.nmpc.d_safe_m + sc.swarm.start_margin_m
    placed = np.empty((n, 3))
    for i in range(n):
        for _ in range(_START_DRAWS):
            p = nominal[i] + rng.uniform(-jitter, jitter, 3)
            p[2] = np.clip(p[2], sc.nmpc.z_min_m, sc.nmpc.z_max_m)
            if i == 0 or np.linalg.norm(placed[:i] - p, axis=1).min() >= apart:
                placed[i] = p
                break
        else:
            raise ConfigError(
                f"swarm.initial_jitter_m: {jitter:g} m around formation.spacing_m = "
                f"{sc.formation.spacing_m:g} m gave agent {i} no start {apart:g} m "
                f"(nmpc.d_safe_m + swarm.start_margin_m) from the others in {_START_DRAWS} "
                "draws; use a smaller jitter or margin"
            )
    return np.hstack([placed, np.zeros((n, 3))])


def check_scenario(sc: EtDmpcScenario) -> tuple[Trajectory, np.ndarray]:
    """Every check before the mission is wired: the path's size, the run's length, a feasible
    start, the backend's install. Returns (the leader's reference, the initial states)."""
    check_path_size(sc)
    ts, settle = sc.simulation.ts_s, sc.simulation.settle_s
    reference = leader_reference(sc)
    reference_s = reference.duration_s
    steps, n = mission_steps(sc, reference), sc.swarm.n_agents
    limit = int(min(MAX_STEPS, MAX_AGENT_STEPS // n))
    if steps > limit:
        fig = isinstance(sc.path, FigureEightPath)
        key = (
            "simulation.settle_s"
            if settle > reference_s
            else ("path.laps" if fig else "path.speed_mps")
        )
        raise ConfigError(
            f"{key}: the run would last {steps * ts:.3g} s (the leader's reference "
            f"{reference_s:.3g} s plus simulation.settle_s = {settle:g} s), {steps:.3g} steps "
            f"of {n} agents at simulation.ts_s = {ts:g} s; a run keeps its trace in memory "
            f"and may have at most {limit:,} steps here ({limit * ts:,.0f} s): shorten the "
            "path or settle_s"
        )
    x0 = initial_states(sc, reference)
    require_backend(sc.nmpc.backend)
    return reference, x0


def d_min(sc: EtDmpcScenario) -> float:
    """The inflated distance (6.17): d_safe + alpha eps L (eps = 0 unless event-triggered)."""
    eps = sc.comm.epsilon if sc.comm.protocol == "event" else 0.0
    return sc.nmpc.d_safe_m + sc.nmpc.alpha * eps * sc.nmpc.scale_l_m


def model(sc: EtDmpcScenario) -> VelocityLag:
    """The velocity-lag model (6.1)-(6.4) of the scenario: every controller's and the plant's."""
    return VelocityLag(ts=sc.simulation.ts_s, tau=sc.nmpc.tau_s)


def settings(sc: EtDmpcScenario, slots: int, lag: VelocityLag) -> DmpcSettings:
    nm, w = sc.nmpc, sc.nmpc.weights
    return DmpcSettings(
        horizon=nm.horizon,
        model=lag,
        v_max=nm.v_max_mps,
        z_min=nm.z_min_m,
        z_max=nm.z_max_m,
        neighbours=slots,
        bandwidth_aware=nm.cost == "bandwidth_aware",
        q_p=w.q_p,
        q_v=w.q_v,
        r=w.r,
        s=w.s,
        gamma_e=w.gamma_e,
        w_xy=w.w_xy,
        w_z=w.w_z,
        w_cov=w.w_cov,
        w_bw=w.w_bw,
        alpha_b=nm.alpha_b,
        z_cov=sc.bandwidth.z_max_m,
        collision_l1=nm.collision_l1,
        collision_l2=nm.collision_l2,
    )


def make_solver(sc: EtDmpcScenario, slots: int, lag: VelocityLag) -> Mpc:
    """One agent's NMPC on the scenario's backend, with the fallback policy of every MPC
    (`controllers.mpc`: the shifted previous plan, then a zero velocity command)."""
    return Mpc(dmpc_ocp(settings(sc, slots, lag)), sc.nmpc.backend, qp=sc.nmpc.qp_solver)


def build_mission(sc: EtDmpcScenario) -> Mission:
    """The ch. 6 mission, checked (`check_scenario`) and wired, nothing simulated."""
    reference, x0 = check_scenario(sc)
    n = sc.swarm.n_agents
    slots = n - 1 if sc.comm.radius_m is None else min(n - 1, PRUNED_SLOTS)
    form = formation(sc)
    lag = model(sc)
    b = sc.bandwidth
    altitude_map = AltitudeMap(b.b_min, b.b_max, b.z_min_m, b.z_max_m)
    c = sc.comm
    trigger = TriggerConfig(
        c.protocol,
        c.deviation == "relative",
        c.padding == "extrapolate",
        c.epsilon,
        c.t_max,
        c.period,
        c.delta,
    )
    agents = [
        DmpcAgent(
            index=i,
            n_agents=n,
            solver=make_solver(sc, slots, lag),
            slots=slots,
            ts=sc.simulation.ts_s,
            horizon=sc.nmpc.horizon,
            trigger=trigger,
            d_min=d_min(sc),
            altitude_map=altitude_map,
            reference=reference if i == 0 else None,
            offset=None if i == 0 else (lambda z, i=i: form.offset(i, z)),
            radius=c.radius_m,
            v_max=sc.nmpc.v_max_mps,
            feedforward=sc.formation.feedforward,
            reachable=lag if sc.nmpc.reachable_set else None,
        )
        for i in range(n)
    ]
    hs = b.hotspots
    field = HotspotField(
        base=b.base,
        centres=np.array([(h.x_m, h.y_m) for h in hs]).reshape(-1, 2),
        peaks=np.array([h.peak for h in hs]),
        sigmas=np.array([h.sigma_m for h in hs]),
    )

    def result(trace: ExecutorTrace) -> EtDmpcResult:
        return et_dmpc_result(trace, sc, reference=reference, formation=form, field=field)

    return Mission(
        plant=build_plant(sc.plant, lag, x0, ts=sc.simulation.ts_s, seed=sc.seed),
        agents=agents,
        sensors=build_sensors(sc.sensors, field, sc.seed),
        transport=build_transport(sc.comm),
        stop=None,
        result=result,
        steps=mission_steps(sc, reference),
        ts=sc.simulation.ts_s,
        seed=sc.seed,  # the transport's loss and jitter draws (the start is drawn above)
    )


def et_dmpc_result(
    trace: ExecutorTrace,
    sc: EtDmpcScenario,
    *,
    reference: Trajectory,
    formation: Formation,
    field: HotspotField,
) -> EtDmpcResult:
    """The result of a ch. 6 trace (states (p, v)), with the formation targets p_1 + delta_i
    (6.5) from the true leader position."""
    ts, states = sc.simulation.ts_s, trace.states
    positions = states[..., :3]
    n, t_count = positions.shape[1], len(positions)
    t = ts * np.arange(t_count)
    ref = reference.positions(t)
    desired = np.empty_like(positions)
    desired[:, 0] = ref
    z_leader = positions[:, 0, 2]
    for i in range(1, n):
        desired[:, i] = positions[:, 0] + formation.offset(i, z_leader)
    info = trace.info
    return EtDmpcResult(
        time=t,
        positions=positions,
        velocities=states[..., 3:],
        inputs=trace.commands,
        reference=ref,
        desired=desired,
        bandwidth=field(positions[:-1, :, 0], positions[:-1, :, 1]),
        z_bw=info["z_bw"],
        broadcast=info["broadcast"].astype(bool),
        deviation=info["deviation"],
        solve_ms=info["solve_ms"],
        trigger_ms=info["trigger_ms"],
        solver_failed=info["solver_failed"].astype(bool),
        neighbours=info["neighbours"].astype(int),
        slack_max=info["slack_max"],
        messages_sent=trace.messages_sent,
        bytes_sent=trace.bytes_sent,
        messages_lost=trace.messages_lost,
        exchange_rounds=trace.rounds,
        area_vertices=sc.area.vertices_array,
        ts_s=ts,
        d_safe_m=sc.nmpc.d_safe_m,
        d_min_m=d_min(sc),
        epsilon=sc.comm.epsilon,
        protocol=sc.comm.protocol,
        wall_time_s=trace.wall_time_s,
    )
