"""Wiring of a leader-follower NMPC swarm from its scenario (ch. 4, and ch. 5 with another
leader reference): the agents with their NMPCs and safety filters, and the mission around them
(single integrators (4.1) as the controllers' model and the plant's, the bandwidth field as the
sensors, the channel of `comm`)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mascot.communication.graphs import actuation_graph
from mascot.controllers.coverage_nmpc import (
    FOLLOWER_WEIGHT_NAMES,
    LEADER_WEIGHT_NAMES,
    AgentLimits,
    CoverageNmpc,
)
from mascot.controllers.safety_filter import SafetyFilter
from mascot.models.dynamics import SingleIntegrator
from mascot.runtime.executor import ExecutorTrace, StopRule
from mascot.swarm.leader_follower.agents import (
    AltitudeReference,
    BandwidthAltitude,
    CoverageAgent,
    FollowerAgent,
    LeaderAgent,
    LeaderReference,
)
from mascot.swarm.leader_follower.result import LeaderFollowerResult, leader_follower_result
from mascot.swarm.mission import Mission
from mascot.swarm.world import (
    altitude_map,
    build_field,
    build_plant,
    build_sensors,
    build_transport,
)

__all__ = ["leader_follower_agents", "leader_follower_mission", "lossy_channel_note"]


def leader_follower_agents(
    sc,
    model: SingleIntegrator,
    reference: LeaderReference,
    start: np.ndarray,
    altitudes: tuple[AltitudeReference, AltitudeReference] | None = None,
) -> tuple[list[CoverageAgent], np.ndarray]:
    """The agents of a leader-follower swarm (ch. 4, and ch. 5 with another `reference`) and
    the actuation graph's edges (E, 2), from the scenario's nmpc, swarm, camera, altitude,
    bandwidth, recovery and safety sections; `start` (N, 3) m is where each takes off.
    `altitudes` (the leader's, the followers') default to H(b), Eq. (4.19).
    `nmpc.du_max_mps` None means no (4.7) rows (Sec. 5.2); the safety filter then brakes
    within one sample."""
    n = sc.swarm.n_agents
    nm, tan_half = sc.nmpc, float(np.tan(np.deg2rad(sc.camera.aperture_deg) / 2))
    z_min, z_max = sc.altitude.z_min_m, sc.altitude.z_max_m
    du_max = np.inf if nm.du_max_mps is None else nm.du_max_mps

    def limits(uxy: float) -> AgentLimits:
        return AgentLimits(
            uxy_max=uxy, uz_max=nm.uz_max_mps, du_max=du_max, z_min=z_min, z_max=z_max
        )

    controllers = [
        CoverageNmpc(
            index=i,
            n_agents=n,
            limits=limits(nm.leader_uxy_max_mps if i == 0 else nm.follower_uxy_max_mps),
            model=model,
            n_p=nm.np,
            n_c=nm.nc,
            r_overlap=nm.r_overlap,
            r_safe=nm.r_safe_m + nm.collision_margin_m / 2,
            tan_half_aperture=tan_half,
            smooth_eps=nm.smooth_eps_m,
            collision_penalty=nm.collision_penalty,
            backend=nm.backend,
            qp=nm.qp_solver,
            levenberg_marquardt=nm.levenberg_marquardt,
        )
        for i in range(n)
    ]
    adjacency = actuation_graph(n, kind=sc.swarm.actuation_graph)
    weights = {
        f"{role}_{state}": np.array(
            [getattr(getattr(nm.weights, f"{role}_{state}"), name, 0.0) for name in names]
        )
        for role, names in (("leader", LEADER_WEIGHT_NAMES), ("follower", FOLLOWER_WEIGHT_NAMES))
        for state in ("tracking", "recovery")
    }  # a weight a cost does not have (w_p in J_1,S, w_f in J_i,T, ...) is 0
    # Without (4.7) an agent can stop within one sample, and the filter brakes at once.
    brake = du_max if np.isfinite(du_max) else 2 * nm.follower_uxy_max_mps
    safety = (
        SafetyFilter(distance=2 * nm.r_safe_m, du_max=brake, ts=sc.simulation.ts_s)
        if sc.safety.filter
        else None
    )
    lead_z, follow_z = altitudes or (BandwidthAltitude(altitude_map(sc)),) * 2
    shared = dict(safety=safety, start=start)

    def role(name: str) -> dict[str, np.ndarray]:
        return {state: weights[f"{name}_{state}"] for state in ("tracking", "recovery")}

    agents = [
        LeaderAgent(
            n,
            controllers[0],
            role("leader"),
            reference=reference,
            enter_ratio=1.0 - sc.recovery.enter_overlap,
            exit_ratio=1.0 - sc.recovery.exit_overlap,
            stall_steps=None
            if sc.recovery.stall_s is None
            else max(1, round(sc.recovery.stall_s / sc.simulation.ts_s)),
            altitude=lead_z,
            **shared,
        )
    ] + [
        FollowerAgent(
            i,
            n,
            controllers[i],
            role("follower"),
            neighbours=np.flatnonzero(adjacency[i]),
            tan_half=tan_half,
            altitude=follow_z,
            **shared,
        )
        for i in range(1, n)
    ]
    return agents, np.argwhere(np.triu(adjacency) > 0)


def leader_follower_mission(
    sc,
    *,
    reference: LeaderReference,
    start: np.ndarray,
    stop: StopRule,
    result: type[LeaderFollowerResult],
    fields: Callable[[ExecutorTrace], dict[str, np.ndarray]],
    altitudes: tuple[AltitudeReference, AltitudeReference] | None = None,
) -> Mission:
    """The mission of a leader-follower scenario: its agents (`leader_follower_agents`, with
    `altitudes`) on the plant of `plant.kind` from `start` (N, 3) m, until `stop` or
    `simulation.max_time_s`. The trace becomes `result` with the system's `fields(trace)`
    (`path_ref`, `path_xy` and what else its result class has)."""
    model = SingleIntegrator(sc.simulation.ts_s)  # the plant's and every NMPC's model
    agents, edges = leader_follower_agents(sc, model, reference, start, altitudes)
    field = build_field(sc)

    def build(trace: ExecutorTrace) -> LeaderFollowerResult:
        return leader_follower_result(
            result,
            trace,
            field=field,
            altitude=altitude_map(sc),
            area_vertices=sc.area.vertices_array,
            actuation_edges=edges,
            aperture_deg=sc.camera.aperture_deg,
            r_safe_m=sc.nmpc.r_safe_m,
            ts_s=sc.simulation.ts_s,
            **fields(trace),
        )

    return Mission(
        plant=build_plant(sc.plant, model, start, ts=sc.simulation.ts_s, seed=sc.seed),
        agents=agents,
        sensors=build_sensors(sc.sensors, field, sc.seed),
        transport=build_transport(sc.comm),
        stop=stop,
        result=build,
        steps=int(round(sc.simulation.max_time_s / sc.simulation.ts_s)),
        ts=sc.simulation.ts_s,
        seed=sc.seed,
    )


def lossy_channel_note(sc) -> str | None:
    """What a user is told before a run on a lossy or delayed channel: the safety filter then
    decides on estimated states, and its guarantee lapses (None on the ideal channel)."""
    if sc.comm.ideal or not sc.safety.filter:
        return None
    return (
        "comm: with loss or delay the safety filter decides on estimated states where a state "
        "message is missing, and its guarantee of 2 R_safe (4.5) lapses; metrics.json counts "
        "those decisions (stale_state_decisions, safety_filter_exact_states)"
    )
