"""Agent-runtime overhead (issue "Agents that talk"), measured by `mascot bench`.

What the lockstep executor and the ideal transport add per agent and control step: six agents
that do almost nothing (each broadcasts its state in a first round and commands in a second,
the ch. 7 pattern; four rounds, the ch. 4 pattern) run under the executor, against the same
agents called by a bare loop that hands each the others' messages directly. Target: <= 20 us
per agent-step.
"""

from __future__ import annotations

import time

import numpy as np

from mascot.benchmarks import BenchRow, one_core
from mascot.models.dynamics import SingleIntegrator
from mascot.runtime.agent import Post, StepContext, StepOutput
from mascot.runtime.executor import LockstepExecutor
from mascot.runtime.plant import ModelPlant
from mascot.runtime.records import StateMsg

TARGET_US = 20.0
N_AGENTS = 6


class _Null:
    """Broadcasts its state, then waits `rounds - 2` more rounds, then commands zero."""

    def __init__(self, index: int, rounds: int) -> None:
        self.index, self.rounds = index, rounds
        self._u = np.zeros(3)
        self._schedule = (frozenset({StateMsg}),) + (frozenset(),) * (rounds - 1)

    def reset(self, seed: int) -> None:
        pass

    def schedule(self, k: int):
        return self._schedule

    def step(self, ctx, measurement, inbox):
        if ctx.round == 0:
            return StepOutput(None, [Post(StateMsg(self.index, ctx.k, measurement, self._u))], {})
        if ctx.round < self.rounds - 1:
            return StepOutput(None, [], {})
        return StepOutput(self._u, [], {"r": ctx.round})


def _bare(agents, x: np.ndarray, steps: int, model) -> None:
    """The same agents without executor or transport: calls in a loop, messages passed on."""
    for agent in agents:
        agent.reset(0)
    for k in range(steps):
        t = 0.1 * k
        heard: list = []
        u = []
        for r in range(agents[0].rounds):
            now = []
            ctx = StepContext(k, t, r)
            for agent in agents:
                out = agent.step(ctx, x[agent.index], heard)
                now += [p.message for p in out.outbox]
                if r == agents[0].rounds - 1:
                    u.append(out.command)
            heard = now
        x = model.step(x, np.array(u))


def _per_agent_step_us(rounds: int, steps: int) -> tuple[float, float]:
    model = SingleIntegrator(0.1)
    x0 = np.zeros((N_AGENTS, 3))
    agents = [_Null(i, rounds) for i in range(N_AGENTS)]
    executor = LockstepExecutor(
        agents, ModelPlant(model, x0), lambda k, t, plant: plant.positions, ts=0.1
    )
    with one_core():
        t0 = time.perf_counter()
        executor.run(steps)
        runtime = time.perf_counter() - t0
        t0 = time.perf_counter()
        _bare(agents, x0, steps, model)
        bare = time.perf_counter() - t0
    per = 1e6 / (steps * N_AGENTS)
    return runtime * per, bare * per


def benchmarks(quick: bool = False) -> list[BenchRow]:
    steps = 2000 if quick else 10000
    rows = []
    for rounds in (2, 4):
        runtime_us, bare_us = _per_agent_step_us(rounds, steps)
        overhead = runtime_us - bare_us
        rows.append(
            BenchRow(
                f"executor overhead per agent-step ({rounds} rounds, N={N_AGENTS})",
                f"{overhead:.1f} us (total {runtime_us:.1f} us)",
                f"bare loop {bare_us:.1f} us",
                runtime_us / bare_us,
                f"overhead <= {TARGET_US:.0f} us",
                overhead <= TARGET_US,
            )
        )
    return rows
