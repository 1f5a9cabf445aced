"""The ch. 4 mission: the leader-follower agents (`systems.path_nmpc.agents`) flown by the
lockstep executor on single integrators (4.1), with the bandwidth field as their sensor.

Each sample every agent measures its position and the bandwidth below it (-> its reference
altitude, Eq. (4.19)); the agents exchange states, plans, risks and the swarm state (Sec. 4.3)
through the transport, solve their NMPCs, filter their commands (`controllers.safety_filter`)
and the plant integrates them. The mission ends when the leader has reached the path's end.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from mascot.environment.bandwidth import BandwidthField, reference_altitude
from mascot.models.dynamics import SingleIntegrator
from mascot.planners.paths import ArcLengthPath
from mascot.runtime.executor import ExecutorTrace, LockstepExecutor
from mascot.runtime.plant import Plant
from mascot.runtime.transport import Transport
from mascot.systems.path_nmpc.agents import CoverageAgent, Measurement
from mascot.systems.path_nmpc.result import SwarmResult

__all__ = ["SwarmMission"]

ProgressCallback = Callable[[float, float], None]


@dataclass
class SwarmMission:
    """A wired ch. 4 mission: built by `mascot.scenarios.build`, run with `run()`."""

    agents: list[CoverageAgent]  # leader first
    model: SingleIntegrator
    path: ArcLengthPath | None  # None: a subclass plans the reference online (ch. 5)
    field: BandwidthField
    initial_positions: np.ndarray  # (N, 3) m
    actuation_edges: np.ndarray  # (E, 2) agent indices
    b_range: tuple[float, float]  # kbit/s
    z_range: tuple[float, float]  # m
    max_time: float
    aperture_deg: float
    r_safe: float
    area_vertices: np.ndarray  # (V, 2) m, the target area's polygon, counter-clockwise
    goal_tolerance: float = 1.0  # m, leader distance to the path's end that completes it
    result_type: ClassVar[type[SwarmResult]] = SwarmResult

    def run(self, progress: ProgressCallback | None = None) -> SwarmResult:
        """Simulate until the leader reaches the path's end or `max_time`; return the trace.

        `progress(t, max_time)` is called every simulated second (for a progress bar).
        """
        return self.run_with_trace(progress)[0]

    def run_with_trace(
        self,
        progress: ProgressCallback | None = None,
        *,
        transport: Transport | None = None,
        record_calls: tuple[int, ...] = (),
    ) -> tuple[SwarmResult, ExecutorTrace]:
        """`run`, also returning the executor's trace (with the calls of `record_calls`)."""

        def sense(k: int, t: float, states: np.ndarray) -> list[Measurement]:
            b = self.field(states[:, 0], states[:, 1])
            return [Measurement(states[i], float(b[i])) for i in range(len(states))]

        plant = Plant(self.model, self.initial_positions)
        executor = LockstepExecutor(
            self.agents, plant, sense, ts=self.model.ts, transport=transport
        )
        steps = int(round(self.max_time / self.model.ts))
        trace = executor.run(steps, stop=self._stop, progress=progress, record_calls=record_calls)
        return self._result(trace), trace

    def _stop(self, k: int, states: np.ndarray, info: list[dict]) -> bool:
        """The mission is complete: the leader reached the path's end."""
        leader, end = info[0], self.path.end
        return leader["at_end"] and np.linalg.norm(states[0, :2] - end) <= self.goal_tolerance

    def _reference(self, trace: ExecutorTrace) -> dict[str, np.ndarray]:
        """The result's `path_ref` (the leader's reference at every sample) and `path_xy`."""
        leader = trace.agent_info[0]
        return {
            "path_ref": np.vstack(
                [self.path.point(0.0), leader.get("path_point", np.zeros((0, 2)))]
            ),
            "path_xy": self.path.xy[np.linspace(0, len(self.path.xy) - 1, 1000).astype(int)],
        }

    def _extra(self, trace: ExecutorTrace) -> dict:
        """Fields a subclass's result adds (none here)."""
        return {}

    def _result(self, trace: ExecutorTrace) -> SwarmResult:
        n, t_count = len(self.agents), len(trace.states)
        # What each agent measured at each sample: the field at its recorded position.
        bandwidth = self.field(trace.states[..., 0], trace.states[..., 1])
        empty = np.zeros((0, n))
        info = {k: trace.info.get(k, empty) for k in ("recovery", "solve_ms")}
        info |= {
            k: trace.info.get(k, empty).astype(bool) for k in ("solver_failed", "safety_active")
        }
        z_ref = reference_altitude(
            bandwidth,
            b_min=self.b_range[0],
            b_max=self.b_range[1],
            z_min=self.z_range[0],
            z_max=self.z_range[1],
        )
        return self.result_type(
            time=self.model.ts * np.arange(t_count),
            positions=trace.states,
            inputs=trace.commands,
            z_ref=z_ref,
            bandwidth=bandwidth,
            recovery=info["recovery"][:, 0].astype(bool),
            solve_ms=info["solve_ms"],
            solver_failed=info["solver_failed"],
            safety_active=info["safety_active"],
            area_vertices=np.array(self.area_vertices, dtype=float),
            bandwidth_grid=self.field.values,
            bandwidth_cell_m=float(self.field.cell_m),
            actuation_edges=np.asarray(self.actuation_edges, dtype=int).reshape(-1, 2),
            messages_sent=trace.messages_sent,
            bytes_sent=trace.bytes_sent,
            exchange_rounds=trace.rounds,
            ts_s=self.model.ts,
            aperture_deg=self.aperture_deg,
            r_safe_m=self.r_safe,
            mission_complete=trace.stopped,
            **self._reference(trace),
            **self._extra(trace),
        )
