"""Turn a validated grid scenario (thesis ch. 7) into a wired `Mission`.

Geometric checks (a path that leaves the area) raise `ConfigError` naming the key. The bandwidth
field comes from `seed` exactly as for ch. 4, so both strategies can fly over the same one; the
random start positions come from an independent child of the same seed.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from mascot.errors import ConfigError
from mascot.models.dynamics import DoubleIntegrator
from mascot.planners.grid_formation import GridLayout
from mascot.planners.rendezvous import assign_cells, random_start
from mascot.runtime.executor import ExecutorTrace
from mascot.scenarios.schema import MAX_AGENT_STEPS, MAX_STEPS
from mascot.swarm.mission import Mission
from mascot.swarm.world import (
    altitude_map,
    build_field,
    build_plant,
    build_sensors,
    build_transport,
    check_path,
    check_start_separation,
)
from mascot.systems.grid.plan import GridPlan
from mascot.systems.grid.result import GridResult
from mascot.systems.grid.schema import SwarmGridScenario

__all__ = ["build_grid_mission", "check_grid", "grid_plan", "grid_result"]


def check_grid(sc: SwarmGridScenario) -> GridPlan:
    """Every check beyond the schema: the path lies in the area, a random start can be drawn
    in its box, the grid's agents start at least 2 r_safe apart (a random start keeps its
    own separation, checked by the schema), and the rendezvous fits the trace's steps.
    Returns the mission's plan."""
    plan = grid_plan(sc)  # draws the random start, refused if it cannot be
    if sc.grid.start == "grid":
        check_start_separation(
            plan.grid_at_start(), 2 * sc.grid.r_safe_m, "grid.gamma_m",
            "lower it or start higher (grid.initial_altitude_m)",
        )  # fmt: skip
    else:
        _check_rendezvous_length(sc, plan)
    return plan


def _check_rendezvous_length(sc: SwarmGridScenario, plan: GridPlan) -> None:
    """ConfigError naming `grid.rendezvous_speed_mps` if the rendezvous' step budget on top of
    the mission's steps would not fit the trace caps (`check_run_length`'s, for the swarm)."""
    rendezvous = plan.rendezvous()
    lines, budget, n = rendezvous.lines, rendezvous.budget_steps, plan.layout.n_agents
    limit = min(MAX_STEPS, MAX_AGENT_STEPS / n)
    if budget + plan.mission_steps > limit:
        raise ConfigError(
            f"grid.rendezvous_speed_mps: the rendezvous may take {budget:,} steps "
            f"({lines.duration_s:.3g} s along its longest line at {plan.rendezvous_speed:g} m/s "
            f"plus {plan.rendezvous_settle_s:g} s to settle) on top of the mission's "
            f"{plan.mission_steps} steps; a run keeps its trace in memory and may have at most "
            f"{limit:,.0f} steps of {n} agents here: raise it, or shrink grid.start_box_m or "
            f"simulation.max_time_s"
        )


def grid_plan(sc: SwarmGridScenario) -> GridPlan:
    """The mission's configuration, the random start drawn (seeded by `seed`'s first child)."""
    g = sc.grid
    plan = GridPlan(
        layout=GridLayout.from_cells(g.cells),
        path=check_path(sc),
        path_speed=sc.path_speed_mps,
        altitude=altitude_map(sc),
        z0=g.initial_altitude_m,
        kp=g.kp,
        kd=g.kd,
        m=g.m_mps,
        gamma=g.gamma_m,
        corner_rule=g.corner_rule,
        ts=sc.simulation.ts_s,
        max_time=sc.simulation.max_time_s,
        aperture_deg=sc.camera.aperture_deg,
        r_safe=g.r_safe_m,
        area_vertices=sc.area.vertices_array,
        rendezvous_speed=g.rendezvous_speed_mps,
        rendezvous_tolerance=g.rendezvous_tolerance_m,
    )
    if g.start == "random":
        rng = np.random.default_rng(np.random.SeedSequence(sc.seed).spawn(1)[0])
        starts = random_start(
            rng,
            plan.path.start,
            plan.layout.n_agents,
            box_m=g.start_box_m,
            min_separation_m=g.start_min_separation_m,
        )
        plan = replace(plan, rendezvous_start=starts[assign_cells(starts, plan.grid_at_start())])
    return plan


def build_grid_mission(sc: SwarmGridScenario) -> Mission:
    """The ch. 7 mission: the grid agents on double integrators (7.1) at the control rate,
    with the bandwidth field as their sensor; the rendezvous (if any), then the mission until
    the leader reaches the path's end or `simulation.max_time_s` of mission (`check_grid`'s
    checks made first)."""
    plan = check_grid(sc)
    field = build_field(sc)
    rendezvous = plan.rendezvous()
    steps, end = plan.mission_steps, plan.path.end
    n = plan.layout.n_agents
    x0 = np.column_stack([plan.start(), np.zeros((n, 3))])

    def stop(k: int, states: np.ndarray, info: list[dict]) -> bool:
        leader = info[0]
        if leader["mission_step"] + 1 >= steps:
            return True
        return leader["at_end"] and np.linalg.norm(states[0, :2] - end) <= plan.goal_tolerance

    def result(trace: ExecutorTrace) -> GridResult:
        return grid_result(trace, plan, field)

    budget = 0 if rendezvous is None else rendezvous.budget_steps
    return Mission(
        plant=build_plant(sc.plant, DoubleIntegrator(plan.ts), x0, ts=plan.ts, seed=sc.seed),
        agents=plan.agents(),
        sensors=build_sensors(sc.sensors, field, sc.seed),
        transport=build_transport(sc.comm),
        stop=stop,
        result=result,
        steps=budget + steps,
        ts=plan.ts,
        horizon=plan.max_time + (0.0 if rendezvous is None else rendezvous.lines.duration_s),
        seed=sc.seed,
    )


def grid_result(trace: ExecutorTrace, plan: GridPlan, field) -> GridResult:
    """The result of a ch. 7 trace (states are (p, v), (7.1)); what each agent measured is the
    field at its recorded position."""
    states, n = trace.states, plan.layout.n_agents
    leader = trace.agent_info[0]
    mission = leader["mission_step"] >= 0
    last_ref = leader["reference"][-1, :2] if len(mission) else plan.path.point(0.0)
    end = plan.path.end
    return GridResult(
        time=plan.ts * np.arange(len(states)),
        positions=states[:, :, :3],
        velocities=states[:, :, 3:],
        inputs=trace.commands,
        references=trace.info["reference"].reshape(-1, n, 3),
        bandwidth=field(states[..., 0], states[..., 1]),
        path_ref=np.vstack([leader["carrot"].reshape(-1, 2), last_ref]),
        cells=plan.layout.cells.copy(),
        path_xy=plan.path.xy[np.linspace(0, len(plan.path.xy) - 1, 1000).astype(int)],
        area_vertices=np.array(plan.area_vertices, dtype=float),
        bandwidth_grid=field.values,
        bandwidth_cell_m=float(field.cell_m),
        rendezvous_start=plan.start()[:, :2],
        messages_sent=trace.messages_sent,
        bytes_sent=trace.bytes_sent,
        messages_lost=trace.messages_lost,
        exchange_rounds=trace.rounds,
        ts_s=plan.ts,
        aperture_deg=plan.aperture_deg,
        r_safe_m=plan.r_safe,
        m_mps=plan.m,
        kp=plan.kp,
        kd=plan.kd,
        path_speed_mps=plan.path_speed,
        gamma_m=plan.gamma,
        mission_start=int(np.argmax(mission)) if mission.any() else len(mission),
        rendezvous_converged=bool(leader["converged"][-1]) if len(mission) else True,
        mission_complete=bool(
            len(mission)
            and leader["at_end"][-1]
            and np.linalg.norm(states[-1, 0, :2] - end) <= plan.goal_tolerance
        ),
    )
