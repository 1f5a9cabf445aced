"""Wiring of a ch. 6 scenario: the leader's reference, the formation, the initial states, one
NMPC agent per drone, the transport; every check that needs more than the schema."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mascot.controllers.formation_dmpc import DmpcSettings, dmpc_ocp
from mascot.environment.bandwidth import HotspotField
from mascot.errors import ConfigError
from mascot.planners.trajectories import FigureEight, PathAtSpeed, Trajectory, lawnmower_path
from mascot.runtime.transport import IdealTransport, LossyTransport, Transport
from mascot.scenarios.schema import check_run_length
from mascot.systems.et_dmpc.agents import AltitudeMap, DmpcAgent, TriggerConfig
from mascot.systems.et_dmpc.mission import EtDmpcMission
from mascot.systems.et_dmpc.schema import EtDmpcScenario, FigureEightPath

__all__ = [
    "Formation",
    "build_mission",
    "check_scenario",
    "initial_states",
    "leader_reference",
]

# Draws of one agent's initial jitter before giving up on a start d_safe from the others.
_START_DRAWS = 10_000
# Neighbour slots of a pruned agent's NMPC (comm.radius_m set): its problem size.
PRUNED_SLOTS = 8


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


def mission_steps(sc: EtDmpcScenario) -> int:
    """Control steps: the leader's reference, then `simulation.settle_s`."""
    seconds = leader_reference(sc).duration_s + sc.simulation.settle_s
    return int(np.ceil(seconds / sc.simulation.ts_s - 1e-9))


def initial_states(sc: EtDmpcScenario) -> np.ndarray:
    """(N, 6) at rest: the nominal formation at the reference's start, each coordinate
    jittered uniformly within +-swarm.initial_jitter_m (seeded by `seed`); agent by agent, a
    draw closer than nmpc.d_safe_m to an agent already placed is redrawn. Altitudes are
    clipped into the NMPC's band."""
    n, form = sc.swarm.n_agents, formation(sc)
    start = leader_reference(sc).positions(np.zeros(1))[0]
    start[2] = sc.swarm.initial_altitude_m
    nominal = np.array([start + form.offset(i, np.array([start[2]]))[0] for i in range(n)])
    rng = np.random.default_rng(sc.seed)
    jitter, d_safe = sc.swarm.initial_jitter_m, sc.nmpc.d_safe_m
    placed = np.empty((n, 3))
    for i in range(n):
        for _ in range(_START_DRAWS):
            p = nominal[i] + rng.uniform(-jitter, jitter, 3)
            p[2] = np.clip(p[2], sc.nmpc.z_min_m, sc.nmpc.z_max_m)
            if i == 0 or np.linalg.norm(placed[:i] - p, axis=1).min() >= d_safe:
                placed[i] = p
                break
        else:
            raise ConfigError(
                f"swarm.initial_jitter_m: {jitter:g} m around formation.spacing_m = "
                f"{sc.formation.spacing_m:g} m gave agent {i} no start nmpc.d_safe_m = "
                f"{d_safe:g} m from the others in {_START_DRAWS} draws; use a smaller jitter"
            )
    return np.hstack([placed, np.zeros((n, 3))])


def check_scenario(sc: EtDmpcScenario) -> None:
    """Every check before the run: run length, a feasible start, the backend's install."""
    seconds = mission_steps(sc) * sc.simulation.ts_s
    try:
        check_run_length(seconds, sc.simulation.ts_s, sc.swarm.n_agents)
    except ValueError:
        raise ConfigError(
            f"simulation.settle_s: the run would last {seconds:.3g} s (the leader's reference "
            f"plus settle_s) of {sc.swarm.n_agents} agents at {sc.simulation.ts_s:g} s steps, "
            "more than a run's trace may hold; shorten the path or settle_s"
        ) from None
    initial_states(sc)
    if sc.nmpc.backend == "acados":
        try:
            from mascot.controllers.acados_backend import require_acados

            require_acados()
        except ImportError as exc:
            raise ConfigError(f"nmpc.backend: {exc}") from None


def d_min(sc: EtDmpcScenario) -> float:
    """The inflated distance (6.17): d_safe + alpha eps L (eps = 0 unless event-triggered)."""
    eps = sc.comm.epsilon if sc.comm.protocol == "event" else 0.0
    return sc.nmpc.d_safe_m + sc.nmpc.alpha * eps * sc.nmpc.scale_l_m


def settings(sc: EtDmpcScenario, slots: int) -> DmpcSettings:
    nm, w = sc.nmpc, sc.nmpc.weights
    return DmpcSettings(
        horizon=nm.horizon,
        ts=sc.simulation.ts_s,
        tau=nm.tau_s,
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


def make_solver(sc: EtDmpcScenario, slots: int):
    """One agent's NMPC on the scenario's backend."""
    ocp = dmpc_ocp(settings(sc, slots))
    if sc.nmpc.backend == "acados":
        from mascot.controllers.acados_backend import AcadosOcpBackend

        return AcadosOcpBackend(ocp)
    from mascot.controllers.ocp import OcpSolver

    return OcpSolver(ocp, sc.nmpc.backend, qp=sc.nmpc.qp_solver)


def make_transport(sc: EtDmpcScenario) -> Transport:
    """Ideal, or lossy/delayed. A plan sent at step k is used from step k + 1 (+ the delay):
    the one-round agents read at step k + 1 what was sent at k, hence the 1 + delay."""
    c = sc.comm
    if c.loss == 0 and c.delay_steps == 0 and c.jitter_steps == 0:
        return IdealTransport()
    return LossyTransport(loss=c.loss, delay_steps=1 + c.delay_steps, jitter_steps=c.jitter_steps)


def build_mission(sc: EtDmpcScenario) -> EtDmpcMission:
    n = sc.swarm.n_agents
    slots = n - 1 if sc.comm.radius_m is None else min(n - 1, PRUNED_SLOTS)
    form = formation(sc)
    reference = leader_reference(sc)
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
            solver=make_solver(sc, slots),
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
    return EtDmpcMission(
        agents=agents,
        ts=sc.simulation.ts_s,
        tau=sc.nmpc.tau_s,
        field=field,
        x0=initial_states(sc),
        steps=mission_steps(sc),
        reference=reference,
        formation=form,
        transport=make_transport(sc),
        d_safe=sc.nmpc.d_safe_m,
        d_min=d_min(sc),
        area_vertices=sc.area.vertices_array,
        epsilon=c.epsilon,
        protocol=c.protocol,
        seed=sc.seed,
    )
