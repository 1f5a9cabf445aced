"""The ch. 6 mission: one `DmpcAgent` per drone flown by the lockstep executor on the
velocity-lag model (6.1)-(6.4), with the hotspot bandwidth field (6.6) as their sensor.

The run lasts the leader's reference plus a settling time; the trace records every agent's
broadcasts, deviations and solve times, and the formation targets p_1 + delta_i (6.5) from the
true leader position for the RMSE of Sec. 6.6.4.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mascot.environment.bandwidth import HotspotField
from mascot.models.dynamics import VelocityLag
from mascot.planners.trajectories import Trajectory
from mascot.runtime.executor import ExecutorTrace, LockstepExecutor
from mascot.runtime.plant import Plant
from mascot.runtime.transport import Transport
from mascot.systems.et_dmpc.agents import DmpcAgent, Measurement
from mascot.systems.et_dmpc.result import EtDmpcResult

if TYPE_CHECKING:  # build wires missions, so it imports this module
    from mascot.systems.et_dmpc.build import Formation

__all__ = ["EtDmpcMission"]

ProgressCallback = Callable[[float, float], None]


@dataclass
class EtDmpcMission:
    """A wired ch. 6 mission (built by `systems.et_dmpc.build`)."""

    agents: list[DmpcAgent]
    ts: float
    tau: float
    field: HotspotField
    x0: np.ndarray  # (N, 6)
    steps: int
    reference: Trajectory
    formation: Formation  # delta_i, for the RMSE's targets
    transport: Transport
    d_safe: float
    d_min: float
    area_vertices: np.ndarray  # (V, 2) m, the target area's polygon, counter-clockwise
    epsilon: float
    protocol: str
    seed: int = 0  # the transport's loss and jitter draws (the start is drawn in build)

    def run(self, progress: ProgressCallback | None = None) -> EtDmpcResult:
        return self.run_with_trace(progress)[0]

    def run_with_trace(
        self, progress: ProgressCallback | None = None, *, record_calls: tuple[int, ...] = ()
    ) -> tuple[EtDmpcResult, ExecutorTrace]:
        def sense(k: int, t: float, states: np.ndarray) -> list[Measurement]:
            b = self.field(states[:, 0], states[:, 1])
            return [Measurement(states[i].copy(), float(b[i])) for i in range(len(states))]

        model = VelocityLag(ts=self.ts, tau=self.tau)
        executor = LockstepExecutor(
            self.agents, Plant(model, self.x0), sense, ts=self.ts, transport=self.transport
        )
        start = time.perf_counter()
        trace = executor.run(
            self.steps, seed=self.seed, progress=progress, record_calls=record_calls
        )
        return self._result(trace, time.perf_counter() - start), trace

    def _result(self, trace: ExecutorTrace, wall_s: float) -> EtDmpcResult:
        states = trace.states
        positions = states[..., :3]
        n, t_count = positions.shape[1], len(positions)
        t = self.ts * np.arange(t_count)
        reference = self.reference.positions(t)
        desired = np.empty_like(positions)
        desired[:, 0] = reference
        z_leader = positions[:, 0, 2]
        for i in range(1, n):
            desired[:, i] = positions[:, 0] + self.formation.offset(i, z_leader)
        info = trace.info
        lost = getattr(self.transport, "lost", np.zeros(n, dtype=np.int64))
        return EtDmpcResult(
            time=t,
            positions=positions,
            velocities=states[..., 3:],
            commands=trace.commands,
            reference=reference,
            desired=desired,
            bandwidth=self.field(positions[:-1, :, 0], positions[:-1, :, 1]),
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
            lost=np.asarray(lost, dtype=np.int64),
            exchange_rounds=trace.rounds,
            area_vertices=np.array(self.area_vertices, dtype=float),
            ts_s=self.ts,
            d_safe_m=self.d_safe,
            d_min_m=self.d_min,
            epsilon=self.epsilon,
            protocol=self.protocol,
            wall_time_s=wall_s,
        )
