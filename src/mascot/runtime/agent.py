"""The agent boundary: what an agent is given, and what it gives back, each control step.

An agent sees only its own measurement, its own state and the messages in its inbox; what it
tells the others it posts in its outbox. That one rule is what lets the same agent run in one
process under the lockstep executor, under a lossy transport, or as a separate process over a
middleware.

A control step may take several exchange rounds (state first, then a decision taken from the
states, then the command). Each agent declares its rounds (`schedule(k)`): one entry per round,
the message types it may post in that round; it returns its command in the last one and None
before. The executor steps it once per declared round, tells it where it is (`StepContext`:
the step k, the time t, the round), delivers what arrived since its previous call, and checks
that it keeps to its schedule. Whatever has arrived is all an agent may count on: a message
that was lost or is late is not an error, and the agent decides with the last one it has or a
documented default (each system's agents say which).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple, Protocol

import numpy as np

from mascot.runtime.messages import Message

__all__ = ["Agent", "Post", "Schedule", "StepContext", "StepOutput"]

# One entry per exchange round of a step: the message types the agent may post in it. The
# agent returns its command in the last round.
Schedule = tuple[frozenset[type[Message]], ...]


class StepContext(NamedTuple):
    """Where the executor is: control step `k`, its time `t` = k Ts (s), exchange `round`."""

    k: int
    t: float
    round: int


class Post(NamedTuple):
    """A message to send, to the listed agents (None: to every other agent)."""

    message: Message
    to: Sequence[int] | None = None


class StepOutput(NamedTuple):
    """What `Agent.step` returns.

    command : (n_u,) the input for the plant in the agent's last round, None before
    outbox : messages to send now
    info : what the agent reports for the trace (same keys every step, in its last round)
    """

    command: np.ndarray | None
    outbox: list[Post]
    info: dict[str, Any]


class Agent(Protocol):
    """One agent of a swarm; `index` is its address on the transport (0 is the leader).

    `bounds` is (lo, hi), each (n_u,): every command it returns lies within them
    (`mascot.testing.check_agent` holds it to that, whatever its inbox held).
    """

    index: int
    bounds: tuple[np.ndarray, np.ndarray]

    def reset(self, seed: int) -> None:
        """Forget everything of a previous run; `seed` drives any randomness it has."""

    def schedule(self, k: int) -> Schedule:
        """The exchange rounds of control step k (see the module docstring)."""

    def step(self, ctx: StepContext, measurement: Any, inbox: list[Message]) -> StepOutput:
        """One round of control step `ctx.k` (see the module docstring)."""
