"""The lockstep executor: every agent takes each control step together, in a fixed order.

A control step k runs four phases:

1. measure: the sensors read every agent's measurement from the true states;
2. exchange: every undecided agent is given the messages that reached it (what was posted
   in the previous round), then stepped (`Agent.step`) in index order; what it posts goes to
   the transport;
3. decide: an agent that returns a command is done for this step; one that returns none is
   stepped again in the next exchange round, until every agent has decided (`rounds` in the
   trace says how many rounds each step took);
4. actuate: the plant applies all commands at once.

Nothing here depends on the wall clock or on dict/set order, so a run is deterministic for
its seed: each agent is reset with its own child of `SeedSequence(seed)`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from mascot.runtime.agent import Agent
from mascot.runtime.messages import Message
from mascot.runtime.plant import Plant, Sensors
from mascot.runtime.transport import IdealTransport, Transport
from mascot.seeds import child_seeds

__all__ = ["Call", "ExecutorTrace", "LockstepExecutor"]

# Rounds after which a step that still has undecided agents is a protocol error.
MAX_ROUNDS = 16

ProgressCallback = Callable[[float, float], None]
# stop(k, states after step k, infos of step k) -> end the run after this step
StopRule = Callable[[int, np.ndarray, list[dict[str, Any]]], bool]


class Call(NamedTuple):
    """One recorded `Agent.step` call: its inputs and what it returned."""

    t: float
    measurement: Any
    inbox: list[Message]
    command: np.ndarray | None
    outbox: list[Message]


@dataclass
class ExecutorTrace:
    """What a run of the executor recorded; arrays are (time, agent, ...).

    states (T+1, N, n_x); commands (T, N, n_u); info: each key every agent reports, (T, N, ...);
    agent_info: per agent, every key it reports, (T, ...); rounds (T,) exchange rounds per
    step; messages_sent, bytes_sent (N,) over the run; stopped: the stop rule ended the run
    (rather than max_steps); calls: agent index -> its recorded calls (for those asked for).
    """

    states: np.ndarray
    commands: np.ndarray
    info: dict[str, np.ndarray]
    agent_info: list[dict[str, np.ndarray]]
    rounds: np.ndarray
    messages_sent: np.ndarray
    bytes_sent: np.ndarray
    stopped: bool = False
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

        `progress(t, horizon)` is called every simulated second (horizon: max_steps * ts).
        """
        n, ts = len(self.agents), self.ts
        for agent, s in zip(self.agents, child_seeds(seed, n), strict=True):
            agent.reset(s)
        self.plant.reset()
        transport = self.transport
        transport.reset(n, seed)
        recorded = {i: [] for i in record_calls}
        states, commands, infos, rounds = [self.plant.state.copy()], [], [], []
        report_every = max(1, int(round(1.0 / ts)))
        horizon = max_steps * ts if horizon is None else horizon
        stopped = False
        for k in range(max_steps):
            t = k * ts
            measurements = self.sense(k, t, self.plant.state)
            transport.tick(k)
            command: list[np.ndarray | None] = [None] * n
            info: list[dict[str, Any]] = [{}] * n
            waiting = list(range(n))
            r = 0
            while waiting:
                if r == MAX_ROUNDS:
                    raise RuntimeError(
                        f"step {k}: agents {waiting} still undecided after {r} exchange rounds"
                    )
                still = []
                # Inboxes first: what is posted in this round arrives in the next one.
                inboxes = [transport.deliver(i) for i in waiting]
                for i, inbox in zip(waiting, inboxes, strict=True):
                    out = self.agents[i].step(t, measurements[i], inbox)
                    for post in out.outbox:
                        transport.send(post.message, post.to)
                    if i in recorded:
                        sent = [p.message for p in out.outbox]
                        recorded[i].append(Call(t, measurements[i], inbox, out.command, sent))
                    if out.command is None:
                        still.append(i)
                    else:
                        command[i], info[i] = out.command, out.info
                waiting = still
                r += 1
            u = np.array(command, dtype=float)
            states.append(self.plant.actuate(u).copy())
            commands.append(u)
            infos.append(info)
            rounds.append(r)
            if progress is not None and (k + 1) % report_every == 0:
                progress(min((k + 1) * ts, horizon), horizon)
            if stop is not None and stop(k, self.plant.state, info):
                stopped = True
                break
        common, own = _stack(infos, n)
        return ExecutorTrace(
            states=np.array(states),
            commands=np.array(commands).reshape(len(commands), n, self.plant.model.n_u),
            info=common,
            agent_info=own,
            rounds=np.array(rounds, dtype=int),
            messages_sent=transport.messages_sent,
            bytes_sent=transport.bytes_sent,
            stopped=stopped,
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
