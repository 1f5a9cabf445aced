"""The contract a thesis system fulfils: a `System` names its scenario model, the `Runner`
that checks, simulates and plots it, and its studies.

Each folder of `mascot.systems` exports one `SYSTEM`; `mascot.run.registry` lists them, and
scenario dispatch, `mascot run` and `mascot reproduce` are read off that list. The heavy modules
(NMPC, numba loops, plots) are imported inside the runner's functions, so that listing the
systems stays cheap.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from pydantic import BaseModel

__all__ = ["ProgressCallback", "Runner", "System"]

# progress(t, horizon): t of horizon simulated seconds done (for a progress bar)
ProgressCallback = Callable[[float, float], None]


@dataclass(frozen=True)
class Runner:
    """How one kind of scenario is checked, simulated and plotted.

    check: every check that needs more than the schema, before any long work; simulate:
    (scenario, progress) -> (result, metrics); plot: PNG plots of (scenario, result) into a
    folder; horizon: simulated seconds, for the progress bar; result: the result class (its
    `read` loads a run folder's trace.npz; a class with an `animate(path)` method can be
    animated, `HEADLINE_METRICS` are what `mascot compare` shows); note: said before the run,
    if anything.
    """

    check: Callable[[BaseModel], None]
    simulate: Callable[[BaseModel, ProgressCallback | None], tuple[object, dict]]
    plot: Callable[[BaseModel, object, Path], None]
    horizon: Callable[[BaseModel], float]
    result: type
    note: Callable[[BaseModel], str | None] | None = None

    def read(self, path: Path) -> object:
        """The result container of a trace.npz."""
        return self.result.read(path)

    @property
    def animates(self) -> bool:
        return callable(getattr(self.result, "animate", None))


@dataclass(frozen=True)
class System:
    """A thesis system as a user runs it.

    schema: its scenario model (its `kind`, and `strategy` if it has one, select it);
    runner: how `mascot run` checks, simulates and plots it; studies: `mascot reproduce`
    name -> ("module:attribute" of its `Reproduction`, one-line description).
    """

    name: str
    chapter: str
    schema: type[BaseModel]
    runner: Runner
    studies: dict[str, tuple[str, str]] = field(default_factory=dict)

    @property
    def key(self) -> tuple[str, str | None]:
        """(kind, strategy) of its scenario files; strategy None for a kind with one system."""
        fields = self.schema.model_fields
        strategy = fields["strategy"].default if "strategy" in fields else None
        return fields["kind"].default, strategy
