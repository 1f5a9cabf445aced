"""Child seeds: every stochastic part of a run (an agent, a Monte Carlo run) gets its own."""

from __future__ import annotations

from numpy.random import SeedSequence

__all__ = ["child_seeds"]


def child_seeds(root: int, n: int) -> list[int]:
    """`n` independent seeds spawned from `SeedSequence(root)` (32-bit, so a TOML integer and
    a valid scenario `seed`); the same root always gives the same seeds."""
    return [int(child.generate_state(1)[0]) for child in SeedSequence(root).spawn(n)]
