"""The ch. 7 mission: the grid agents (`systems.grid.agents`) flown by the lockstep executor
on double integrators (7.1) at the control rate, with the bandwidth field as their sensor.

With `rendezvous_start` set, the swarm first flies from there into its grid along
synchronised lines (planners.rendezvous) at the initial altitude, and the mission starts once
every agent has reached its cell; the agents decide that together from their state messages.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from mascot.environment.bandwidth import BandwidthField
from mascot.models.dynamics import DoubleIntegrator
from mascot.planners.grid_formation import GridLayout, formation_offsets
from mascot.planners.paths import ArcLengthPath
from mascot.planners.rendezvous import RendezvousLines
from mascot.runtime.executor import ExecutorTrace, LockstepExecutor
from mascot.runtime.plant import Plant
from mascot.runtime.transport import Transport
from mascot.systems.grid.agents import GridAgent, GridMeasurement, Rendezvous
from mascot.systems.grid.result import GridResult

__all__ = ["GridMission"]

ProgressCallback = Callable[[float, float], None]


@dataclass
class GridMission:
    """A wired ch. 7 mission: built by `mascot.systems.grid.build`, run with `run()`."""

    layout: GridLayout
    path: ArcLengthPath
    path_speed: float  # m/s, speed of the leader's carrot along the path
    field: BandwidthField
    b_range: tuple[float, float]  # kbit/s
    z_range: tuple[float, float]  # m
    z0: float  # m, initial altitude
    kp: float
    kd: float
    m: float
    gamma: float
    corner_rule: str  # "blend" or "thesis", see grid_reference
    ts: float
    max_time: float  # s of mission (the rendezvous comes on top)
    aperture_deg: float
    r_safe: float
    area_vertices: np.ndarray  # (V, 2) m, the target area's polygon, counter-clockwise
    rendezvous_start: np.ndarray | None = None  # (N, 2) m, agent a starts here for cell a
    rendezvous_speed: float = 0.5  # m/s of the longest line's reference
    rendezvous_tolerance: float = 0.1  # m (and m/s): every agent at its cell, nearly at rest
    rendezvous_settle_s: float = 120.0  # s allowed after the lines' references have arrived
    goal_tolerance: float = 1.0  # m, leader distance to the path's end that completes it
    agents: list[GridAgent] = field(default_factory=list)  # from make_agents(), leader first

    def grid_at_start(self) -> np.ndarray:
        """(N, 2) m, the admissible grid around the path's start at the initial altitude."""
        d0 = self.z0 * np.tan(np.deg2rad(self.aperture_deg) / 2)
        return self.path.start + formation_offsets(self.layout, half_side=d0, gamma=self.gamma)

    def _rendezvous(self) -> Rendezvous | None:
        if self.rendezvous_start is None:
            return None
        lines = RendezvousLines(
            np.asarray(self.rendezvous_start, dtype=float),
            self.grid_at_start(),
            speed_mps=self.rendezvous_speed,
        )
        budget = int(np.ceil((lines.duration_s + self.rendezvous_settle_s) / self.ts))
        return Rendezvous(lines, self.rendezvous_tolerance, budget)

    def make_agents(self) -> list[GridAgent]:
        """The agents of this mission as wired now (`build_grid_mission` stores them)."""
        steps = int(round(self.max_time / self.ts))
        shared = dict(
            ts=self.ts,
            kp=self.kp,
            kd=self.kd,
            m=self.m,
            gamma=self.gamma,
            corner_rule=self.corner_rule,
            tan_half=float(np.tan(np.deg2rad(self.aperture_deg) / 2)),
            b_range=self.b_range,
            z_range=self.z_range,
            z0=self.z0,
            rendezvous=self._rendezvous(),
        )
        leader = GridAgent(
            0, self.layout, path=self.path, path_speed=self.path_speed, steps=steps, **shared
        )
        return [leader] + [
            GridAgent(a, self.layout, **shared) for a in range(1, self.layout.n_agents)
        ]

    def run(self, progress: ProgressCallback | None = None) -> GridResult:
        """Simulate (rendezvous, then mission until the path's end or max_time); the trace."""
        return self.run_with_trace(progress)[0]

    def run_with_trace(
        self,
        progress: ProgressCallback | None = None,
        *,
        transport: Transport | None = None,
        record_calls: tuple[int, ...] = (),
    ) -> tuple[GridResult, ExecutorTrace]:
        """`run`, also returning the executor's trace (with the calls of `record_calls`)."""
        n, steps = self.layout.n_agents, int(round(self.max_time / self.ts))
        rendezvous = self._rendezvous()
        start_xy = self.grid_at_start() if rendezvous is None else rendezvous.lines.starts
        x0 = np.column_stack([start_xy, np.full(n, self.z0), np.zeros((n, 3))])

        def sense(k: int, t: float, states: np.ndarray) -> list[GridMeasurement]:
            b = self.field(states[:, 0], states[:, 1])
            return [
                GridMeasurement(s[:3], s[3:], float(bi)) for s, bi in zip(states, b, strict=True)
            ]

        end = self.path.end

        def stop(k: int, states: np.ndarray, info: list[dict]) -> bool:
            leader = info[0]
            if leader["mission_step"] + 1 >= steps:
                return True
            return leader["at_end"] and np.linalg.norm(states[0, :2] - end) <= self.goal_tolerance

        plant = Plant(DoubleIntegrator(self.ts), x0)
        executor = LockstepExecutor(self.agents, plant, sense, ts=self.ts, transport=transport)
        budget = 0 if rendezvous is None else rendezvous.budget_steps
        horizon = self.max_time + (0.0 if rendezvous is None else rendezvous.lines.duration_s)
        trace = executor.run(
            budget + steps,
            stop=stop,
            progress=progress,
            horizon=horizon,
            record_calls=record_calls,
        )
        states = trace.states
        leader = trace.agent_info[0]
        mission = leader["mission_step"] >= 0
        last_ref = leader["reference"][-1, :2] if len(mission) else self.path.point(0.0)
        result = GridResult(
            time=self.ts * np.arange(len(states)),
            positions=states[:, :, :3],
            velocities=states[:, :, 3:],
            inputs=trace.commands,
            references=trace.info["reference"].reshape(-1, n, 3),
            bandwidth=self.field(states[..., 0], states[..., 1]),  # what each agent measured
            path_ref=np.vstack([leader["carrot"].reshape(-1, 2), last_ref]),
            cells=self.layout.cells.copy(),
            path_xy=self.path.xy[np.linspace(0, len(self.path.xy) - 1, 1000).astype(int)],
            area_vertices=np.array(self.area_vertices, dtype=float),
            bandwidth_grid=self.field.values,
            bandwidth_cell_m=float(self.field.cell_m),
            rendezvous_start=np.asarray(start_xy, dtype=float),
            messages_sent=trace.messages_sent,
            bytes_sent=trace.bytes_sent,
            exchange_rounds=trace.rounds,
            ts_s=self.ts,
            aperture_deg=self.aperture_deg,
            r_safe_m=self.r_safe,
            m_mps=self.m,
            kp=self.kp,
            kd=self.kd,
            path_speed_mps=self.path_speed,
            gamma_m=self.gamma,
            mission_start=int(np.argmax(mission)) if mission.any() else len(mission),
            rendezvous_converged=bool(leader["converged"][-1]) if len(mission) else True,
            mission_complete=bool(
                len(mission)
                and leader["at_end"][-1]
                and np.linalg.norm(states[-1, 0, :2] - end) <= self.goal_tolerance
            ),
        )
        return result, trace
