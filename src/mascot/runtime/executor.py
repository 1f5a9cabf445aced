"""The lockstep executor: every agent takes each control step together, in a fixed order.

A control step k runs four phases:

1. measure: the sensors read every agent's measurement from the plant's true states;
2. exchange: the step has as many rounds as its longest schedule (`Agent.schedule(k)`); in
   round r every agent with an r-th round is given the messages that reached it (what was
   posted before, as the transport delivers it; the transport is told the round,
   `Transport.tick(k, r)`), then stepped (`Agent.step`) in index order with the
   `StepContext(k, t, r)`; what it posts goes to the transport;
3. decide: an agent returns its command in its last round (and None before);
4. actuate: the plant applies all commands at once.

The executor checks that every agent keeps to its schedule: a message type it did not declare
for the round, a command before its last round or none in it, is a `ProtocolError` (a bug of
the agent, not a fault of the network: lost messages are the transport's business and never an
error). Nothing here depends on the wall clock or on dict/set order, so a run is deterministic
for its seed: each agent is reset with its own child of `SeedSequence(seed)`, the transport
with the seed itself.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from mascot.runtime.agent import Agent, StepContext
from mascot.runtime.messages import Message
from mascot.runtime.plant import Plant, Sensors
from mascot.runtime.transport import IdealTransport, Transport
from mascot.seeds import child_seeds

__all__ = ["Call", "ExecutorTrace", "LockstepExecutor", "ProtocolError"]

# Rounds a step may declare (a schedule longer than this is a protocol error).
MAX_ROUNDS = 16

ProgressCallback = Callable[[float, float], None]
# stop(k, states after step k, infos of step k) -> end the run after this step
StopRule = Callable[[int, np.ndarray, list[dict[str, Any]]], bool]


class ProtocolError(RuntimeError):
    """An agent did not keep to the schedule it declared."""


class Call(NamedTuple):
    """One recorded `Agent.step` call: its inputs and what it returned."""

    ctx: StepContext
    measurement: Any
    inbox: list[Message]
    command: np.ndarray | None
    outbox: list[Message]


@dataclass
class ExecutorTrace:
    """What a run of the executor recorded; arrays are (time, agent, ...).

    states (T+1, N, n_x); commands (T, N, n_u); info: each key every agent reports, (T, N, ...);
    agent_info: per agent, every key it reports, (T, ...); rounds (T,) exchange rounds per
    step; messages_sent, bytes_sent (N,) over the run; messages_lost (N,) copies lost on the
    way to each agent; stopped: the stop rule ended the run (rather than max_steps);
    wall_time_s: wall-clock time of the run; calls: agent index -> its recorded calls (for
    those asked for).
    """

    states: np.ndarray
    commands: np.ndarray
    info: dict[str, np.ndarray]
    agent_info: list[dict[str, np.ndarray]]
    rounds: np.ndarray
    messages_sent: np.ndarray
    bytes_sent: np.ndarray
    messages_lost: np.ndarray
    stopped: bool = False
    wall_time_s: float = 0.0
    calls: dict[int, list[Call]] = field(default_factory=dict)


class LockstepExecutor:
    """Runs `agents` on `plant` with `sense` as their sensors and `transport` between them."""

    def __init__(
        self,
        agents: Sequence[Agent],
        plant: Plant,
        sense: Sensors,
        *,
        ts: float,
        transport: Transport | None = None,
    ) -> None:
        for i, agent in enumerate(agents):
            if agent.index != i:
                raise ValueError(f"agent {i} has index {agent.index}: agents go in index order")
        self.agents = list(agents)
        self.plant = plant
        self.sense = sense
        self.ts = ts
        self.transport = transport if transport is not None else IdealTransport()

    def run(
        self,
        max_steps: int,
        *,
        seed: int = 0,
        stop: StopRule | None = None,
        progress: ProgressCallback | None = None,
        horizon: float | None = None,
        record_calls: Iterable[int] = (),
    ) -> ExecutorTrace:
        """Run up to `max_steps` control steps (fewer if `stop` says so); return the trace.

        `progress(t, horizon)` is called every simulated second (horizon: max_steps * ts),
        and as `progress(t, t)` at the step `stop` ends the run (the total shrinks to what
        the run lasted, so a progress bar knows it ended early).
        """
        start = time.perf_counter()
        agents, n, ts, plant = self.agents, len(self.agents), self.ts, self.plant
        for agent, s in zip(agents, child_seeds(seed, n), strict=True):
            agent.reset(s)
        plant.reset()
        transport = self.transport
        transport.reset(n, seed)
        recorded = {i: [] for i in record_calls}
        states, commands, infos, rounds = [plant.state.copy()], [], [], []
        report_every = max(1, int(round(1.0 / ts)))
        horizon = max_steps * ts if horizon is None else horizon
        stopped = False
        # Bound once: the loop below runs tens of agent calls per step.
        steppers = [a.step for a in agents]
        deliver, send, tick = transport.deliver, transport.send, transport.tick
        everyone = list(range(n))
        for k in range(max_steps):
            t = k * ts
            measurements = self.sense(k, t, plant)
            schedules = [agent.schedule(k) for agent in agents]
            lasts = [len(s) - 1 for s in schedules]
            n_rounds = max(lasts) + 1
            if n_rounds > MAX_ROUNDS:
                raise ProtocolError(
                    f"step {k}: a schedule of {n_rounds} rounds (at most {MAX_ROUNDS})"
                )
            command: list[np.ndarray | None] = [None] * n
            info: list[dict[str, Any]] = [{}] * n
            for r in range(n_rounds):
                tick(k, r)
                active = everyone if min(lasts) >= r else [i for i in everyone if lasts[i] >= r]
                # Inboxes first: what is posted in this round arrives in a later one.
                inboxes = [deliver(i) for i in active]
                ctx = StepContext(k, t, r)
                for i, inbox in zip(active, inboxes, strict=True):
                    cmd, outbox, out_info = steppers[i](ctx, measurements[i], inbox)
                    if outbox:
                        allowed = schedules[i][r]
                        for message, to in outbox:
                            if type(message) not in allowed:
                                raise ProtocolError(
                                    f"step {k}, round {r}: agent {i} posted a "
                                    f"{type(message).__name__}, which its schedule does not "
                                    "declare for the round"
                                )
                            send(message, to)
                    if r == lasts[i]:
                        if cmd is None:
                            raise ProtocolError(
                                f"step {k}, round {r}: agent {i} returned no command in its "
                                "last round"
                            )
                        command[i], info[i] = cmd, out_info
                    elif cmd is not None:
                        raise ProtocolError(
                            f"step {k}, round {r}: agent {i} returned a command before its "
                            "last round"
                        )
                    if i in recorded:
                        sent = [p.message for p in outbox]
                        recorded[i].append(Call(ctx, measurements[i], inbox, cmd, sent))
            u = np.array(command, dtype=float)
            states.append(plant.actuate(u).copy())
            commands.append(u)
            infos.append(info)
            rounds.append(n_rounds)
            if progress is not None and (k + 1) % report_every == 0:
                progress(min((k + 1) * ts, horizon), horizon)
            if stop is not None and stop(k, plant.state, info):
                stopped = True
                if progress is not None:  # over before the horizon: the total shrinks
                    progress((k + 1) * ts, (k + 1) * ts)
                break
        common, own = _stack(infos, n)
        return ExecutorTrace(
            states=np.array(states),
            commands=np.array(commands).reshape(len(commands), n, plant.n_u),
            info=common,
            agent_info=own,
            rounds=np.array(rounds, dtype=int),
            messages_sent=transport.messages_sent,
            bytes_sent=transport.bytes_sent,
            messages_lost=transport.messages_lost,
            stopped=stopped,
            wall_time_s=time.perf_counter() - start,
            calls=recorded,
        )


def _stack(infos: list[list[dict[str, Any]]], n: int):
    """Per-step, per-agent info dicts -> (T, N, ...) arrays of the keys every agent reports,
    and per agent (T, ...) arrays of all its keys (an agent reports the same keys each step)."""
    if not infos:
        return {}, [{} for _ in range(n)]
    own = [
        {key: np.array([step[i][key] for step in infos]) for key in infos[0][i]} for i in range(n)
    ]
    keys = sorted(set.intersection(*(set(d) for d in infos[0])))
    return {key: np.stack([a[key] for a in own], axis=1) for key in keys}, own
