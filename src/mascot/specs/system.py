"""The contract a thesis system fulfils: a `System` names its scenario model, the `Runner`
that builds, simulates, measures and plots it, and its studies.

Each folder of `mascot.systems` exports one `SYSTEM`; `mascot.run.registry` lists them, and
scenario dispatch, `mascot run` and `mascot reproduce` are read off that list. The heavy modules
(NMPC, numba loops, plots) are imported inside the runner's functions, so that listing the
systems stays cheap.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from pydantic import BaseModel

__all__ = ["ProgressCallback", "Runner", "Startable", "System"]

# progress(t, horizon): t of horizon simulated seconds done (for a progress bar); a run that
# ends early says so as progress(t, t)
ProgressCallback = Callable[[float, float], None]


class Startable(Protocol):
    """A built run, ready for its first simulated step: `run(progress)` simulates it and
    returns the system's result container; `horizon_s` is the simulated seconds it lasts at
    most (a progress bar's total; a run with an end rule may stop before)."""

    horizon_s: float

    def run(self, progress: ProgressCallback | None = None) -> object: ...


@dataclass(frozen=True)
class Runner:
    """How one kind of scenario is built, simulated, measured and plotted.

    build: the run wired from a validated scenario, every check that needs more than the schema
    made on the way (geometry, files, budgets, the controllers and the plant constructed), and
    nothing simulated; metrics: (scenario, result) -> metrics.json's content; plot: PNG plots
    of (scenario, result) into a folder; result: the result class (its `read` loads a run
    folder's trace.npz; a class with an `animate(path)` method can be animated,
    `HEADLINE_METRICS` are what `mascot compare` shows); note: said before the run, if
    anything.
    """

    build: Callable[[BaseModel], Startable]
    metrics: Callable[[BaseModel, object], dict]
    plot: Callable[[BaseModel, object, Path], None]
    result: type
    note: Callable[[BaseModel], str | None] | None = None

    def check(self, scenario: BaseModel) -> None:
        """Every check `mascot run` makes before its first simulated step: the run is built
        and dropped, so a scenario that passes will start."""
        self.build(scenario)

    def simulate(
        self, scenario: BaseModel, progress: ProgressCallback | None = None
    ) -> tuple[object, dict]:
        """(result, metrics) of a scenario: built, simulated, measured."""
        result = self.build(scenario).run(progress)
        return result, self.metrics(scenario, result)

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
