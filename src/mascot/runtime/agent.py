"""The agent boundary: what an agent is given, and what it gives back, each control step.

An agent sees only its own measurement, its own state and the messages in its inbox; what it
tells the others it posts in its outbox. That one rule is what lets the same agent run in one
process under the lockstep executor, under a lossy transport, or as a separate process over a
middleware.

A control step may take several exchange rounds (state first, then a decision taken from the
states, then the command): the executor calls `step` again within the same step, with the
same measurement and the messages that arrived since, until the agent returns a command.
Returning `command=None` means "not decided yet, step me again once the others have spoken".
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple, Protocol

import numpy as np

from mascot.runtime.messages import Message

__all__ = ["Agent", "Post", "StepOutput"]


class Post(NamedTuple):
    """A message to send, to the listed agents (None: to every other agent)."""

    message: Message
    to: Sequence[int] | None = None


class StepOutput(NamedTuple):
    """What `Agent.step` returns.

    command : (n_u,) the input for the plant, or None to ask for another exchange round
    outbox : messages to send now
    info : what the agent reports for the trace (same keys every step once it has decided)
    """

    command: np.ndarray | None
    outbox: list[Post]
    info: dict[str, Any]


class Agent(Protocol):
    """One agent of a swarm; `index` is its address on the transport (0 is the leader)."""

    index: int

    def reset(self, seed: int) -> None:
        """Forget everything of a previous run; `seed` drives any randomness it has."""

    def step(self, t: float, measurement: Any, inbox: list[Message]) -> StepOutput:
        """One call of the control step at time `t`, s (see the module docstring)."""
