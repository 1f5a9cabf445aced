"""One swarm run: agents on a plant, the sensors between the world and them, the transport
between each other, when to stop, and how the executor's trace becomes the system's result.

Every swarm (ch. 4, 5, 6, 7) is a `Mission`: its system wires the parts from the scenario
(`mascot.swarm.world` builds the shared ones) and the `LockstepExecutor` runs them. The plant is
whatever the scenario's `plant.kind` names, so a new plant flies under every swarm without
touching one of them.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mascot.errors import SolverFallbackWarning
from mascot.runtime.agent import Agent
from mascot.runtime.executor import ExecutorTrace, LockstepExecutor, StopRule
from mascot.runtime.plant import Plant, Sensors
from mascot.runtime.transport import Transport

__all__ = ["Mission"]

ProgressCallback = Callable[[float, float], None]


@dataclass
class Mission:
    """A wired swarm run (run it with `run()`).

    plant: the true states; agents: leader first, agent i at index i; sensors: each step's
    measurements from the plant; transport: the channel (reset with `seed` for its loss and
    jitter draws); stop(k, states, infos): ends the run early (None: never); result(trace):
    the system's result container; steps: the most control steps; ts: the control period, s;
    horizon: the simulated seconds the run lasts at most, what a progress bar counts to, when
    its steps do not say it (a grid's rendezvous budget; None: steps * ts); seed: the
    run's seed (each agent is reset with a child of it).
    """

    plant: Plant
    agents: Sequence[Agent]
    sensors: Sensors
    transport: Transport
    stop: StopRule | None
    result: Callable[[ExecutorTrace], Any]
    steps: int
    ts: float
    horizon: float | None = None
    seed: int = 0

    @property
    def horizon_s(self) -> float:
        """Simulated seconds the run lasts at most (`Startable`)."""
        return self.steps * self.ts if self.horizon is None else self.horizon

    def run(self, progress: ProgressCallback | None = None):
        """Simulate; return the result. `progress(t, horizon)` every simulated second."""
        return self.run_with_trace(progress)[0]

    def run_with_trace(
        self, progress: ProgressCallback | None = None, *, record_calls: Iterable[int] = ()
    ) -> tuple[Any, ExecutorTrace]:
        """`run`, also returning the executor's trace (with the calls of `record_calls`)."""
        executor = LockstepExecutor(
            self.agents, self.plant, self.sensors, ts=self.ts, transport=self.transport
        )
        trace = executor.run(
            self.steps,
            seed=self.seed,
            stop=self.stop,
            progress=progress,
            horizon=self.horizon_s,
            record_calls=record_calls,
        )
        _warn_solver_failures(trace)
        return self.result(trace), trace


def _warn_solver_failures(trace: ExecutorTrace) -> None:
    """The one warning of a run whose agents fell back after failed solves (each agent counts
    its failures in its `solver_failed` info; the metrics report `solver_failures`)."""
    failed = trace.info.get("solver_failed")
    if failed is None or not np.any(failed):
        return
    count = int(np.count_nonzero(failed))
    agents = np.flatnonzero(np.any(failed, axis=0)).tolist()
    warnings.warn(
        f"{count} NMPC solves failed in this run (agents {agents}); each fell back to its "
        "shifted previous plan, then to braking (metrics: solver_failures)",
        SolverFallbackWarning,
        stacklevel=3,
    )
