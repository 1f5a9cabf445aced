"""How messages get from one agent to others: the `Transport` interface, the ideal transport
and a lossy, delayed one.

The executor tells the transport where it is (`tick(k, r)`: control step k, exchange round r),
hands every message an agent posts to `send` and asks `deliver` for an agent's inbox each time
it steps that agent. Loss, delay and a real middleware (Zenoh) are implementations of the same
calls; the executor never special-cases them.

Traffic is counted where it is sent: one message and `nbytes` bytes per `send`, whatever the
number of recipients (a broadcast on a shared radio channel costs its size once).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from mascot.runtime.messages import Message

__all__ = ["IdealTransport", "LossyTransport", "Transport"]


class Transport(Protocol):
    """Carries messages between the agents `0 .. n_agents - 1` of one run."""

    def reset(self, n_agents: int, seed: int | None = None) -> None:
        """Forget every pending message and zero the counters."""

    def tick(self, k: int, r: int) -> None:
        """Exchange round r of control step k begins (what a delay in steps counts from)."""

    def send(self, message: Message, to: Sequence[int] | None) -> None:
        """Post `message` from `message.sender` to `to` (None: every other agent)."""

    def deliver(self, agent: int) -> list[Message]:
        """The messages that have reached `agent` since it was last given its inbox."""

    @property
    def messages_sent(self) -> np.ndarray:
        """(N,) int, messages each agent has sent."""

    @property
    def bytes_sent(self) -> np.ndarray:
        """(N,) int, bytes each agent has sent."""

    @property
    def messages_lost(self) -> np.ndarray:
        """(N,) int, copies lost on the way to each agent."""


class _Counted:
    """The traffic counters every transport keeps: what each sender has sent, what was lost
    on the way to each recipient (Python lists: one increment per message sent)."""

    def _reset_counts(self, n_agents: int) -> None:
        self._n = n_agents
        self._messages = [0] * n_agents
        self._bytes = [0] * n_agents
        self._lost = [0] * n_agents

    def _count(self, message: Message) -> None:
        self._messages[message.sender] += 1
        self._bytes[message.sender] += message.nbytes

    @property
    def messages_sent(self) -> np.ndarray:
        return np.array(self._messages, dtype=np.int64)

    @property
    def bytes_sent(self) -> np.ndarray:
        return np.array(self._bytes, dtype=np.int64)

    @property
    def messages_lost(self) -> np.ndarray:
        return np.array(self._lost, dtype=np.int64)


class IdealTransport(_Counted):
    """Every message reaches every recipient, unchanged, before the recipient's next step call
    (the next exchange round), in the order it was sent."""

    def __init__(self) -> None:
        self.reset(0)

    def reset(self, n_agents: int, seed: int | None = None) -> None:
        self._reset_counts(n_agents)
        self._inboxes: list[list[Message]] = [[] for _ in range(n_agents)]

    def tick(self, k: int, r: int) -> None:
        pass

    def send(self, message: Message, to: Sequence[int] | None) -> None:
        sender = message.sender
        self._messages[sender] += 1
        self._bytes[sender] += message.nbytes
        inboxes = self._inboxes
        for j in range(self._n) if to is None else to:
            if j != sender:
                inboxes[j].append(message)

    def deliver(self, agent: int) -> list[Message]:
        inbox = self._inboxes[agent]
        if not inbox:
            return []
        self._inboxes[agent] = []
        return inbox


# Rounds are numbered within a step on this scale: position k * _ROUND_SCALE + r (the executor
# runs at most 16 rounds a step).
_ROUND_SCALE = 64


class LossyTransport(_Counted):
    """Each copy of a message (one per recipient) is lost with probability `loss`, drawn
    independently from the run's seed; one that gets through arrives `delay_steps` control
    steps later than it would on the ideal transport, plus a uniform 0..`jitter_steps` more
    drawn per copy (so copies can overtake each other): a copy sent in round r of step k is
    due in round r + 1 of step k + delay (+ jitter), or at the first round after it that the
    recipient is stepped in. Due copies arrive in the order they were sent. The sender pays for
    every message it sends, lost or not; `delivered` and `messages_lost` count the copies."""

    def __init__(self, *, loss: float = 0.0, delay_steps: int = 0, jitter_steps: int = 0) -> None:
        if not 0.0 <= loss <= 1.0:
            raise ValueError(f"loss must be in [0, 1], got {loss}")
        if delay_steps < 0:
            raise ValueError(f"delay_steps must be >= 0, got {delay_steps}")
        if jitter_steps < 0:
            raise ValueError(f"jitter_steps must be >= 0, got {jitter_steps}")
        self.loss = loss
        self.delay_steps = delay_steps
        self.jitter_steps = jitter_steps
        self.reset(0)

    def reset(self, n_agents: int, seed: int | None = None) -> None:
        self._reset_counts(n_agents)
        self._rng = np.random.default_rng(seed)
        self._now = 0
        self._pending: list[list[tuple[int, Message]]] = [[] for _ in range(n_agents)]
        self.delivered = np.zeros(n_agents, dtype=np.int64)  # copies received, per recipient

    def tick(self, k: int, r: int) -> None:
        self._now = k * _ROUND_SCALE + r

    def send(self, message: Message, to: Sequence[int] | None) -> None:
        self._count(message)
        sender = message.sender
        targets = [j for j in (range(self._n) if to is None else to) if j != sender]
        kept = self._rng.random(len(targets)) >= self.loss
        # No jitter draws without jitter: the loss stream stays what it was.
        extra = (
            self._rng.integers(0, self.jitter_steps + 1, len(targets))
            if self.jitter_steps
            else np.zeros(len(targets), dtype=int)
        )
        # Due in the next round (as on the ideal channel), `delay + jitter` steps later.
        next_round = self._now + 1
        for j, ok, more in zip(targets, kept, extra, strict=True):
            if ok:
                due = next_round + (self.delay_steps + int(more)) * _ROUND_SCALE
                self._pending[j].append((due, message))
            else:
                self._lost[j] += 1

    def deliver(self, agent: int) -> list[Message]:
        pending, now = self._pending[agent], self._now
        due = [m for when, m in pending if when <= now]
        if due:
            self._pending[agent] = [(when, m) for when, m in pending if when > now]
            self.delivered[agent] += len(due)
        return due
