"""How messages get from one agent to others: the `Transport` interface and the ideal one.

The executor hands every message an agent posts to `send` and asks `deliver` for an agent's
inbox each time it steps that agent. Loss, delay, reordering and a real middleware (Zenoh)
are other implementations of the same two calls; the executor never special-cases them.

Traffic is counted where it is sent: one message and `nbytes` bytes per `send`, whatever the
number of recipients (a broadcast on a shared radio channel costs its size once).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np

from mascot.runtime.messages import Message

__all__ = ["IdealTransport", "Transport"]


class Transport(Protocol):
    """Carries messages between the agents `0 .. n_agents - 1` of one run."""

    def reset(self, n_agents: int, seed: int | None = None) -> None:
        """Forget every pending message and zero the counters."""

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


class IdealTransport:
    """Every message reaches every recipient, unchanged, before the recipient's next step call
    (the next exchange round), in the order it was sent."""

    def __init__(self) -> None:
        self.reset(0)

    def reset(self, n_agents: int, seed: int | None = None) -> None:
        self._n = n_agents
        self._inboxes: list[list[Message]] = [[] for _ in range(n_agents)]
        self._messages = np.zeros(n_agents, dtype=np.int64)
        self._bytes = np.zeros(n_agents, dtype=np.int64)

    def send(self, message: Message, to: Sequence[int] | None) -> None:
        sender = message.sender
        self._messages[sender] += 1
        self._bytes[sender] += message.nbytes
        targets = range(self._n) if to is None else to
        for j in targets:
            if j != sender:
                self._inboxes[j].append(message)

    def deliver(self, agent: int) -> list[Message]:
        inbox = self._inboxes[agent]
        if not inbox:
            return []
        self._inboxes[agent] = []
        return inbox

    @property
    def messages_sent(self) -> np.ndarray:
        return self._messages.copy()

    @property
    def bytes_sent(self) -> np.ndarray:
        return self._bytes.copy()
