"""The thesis systems, one folder each: schema, wiring, agents, result, metrics, plots, study.

Each folder's `__init__` exports one `System`; `systems.registry.SYSTEMS` lists them, and the
scenario dispatch (`scenarios.registry`), `mascot run` (`apps.pipeline`) and `mascot
reproduce` (`apps.studies`) are read off that list. The heavy modules (NMPC, numba loops,
plots) are imported inside the runner's functions, so listing the systems stays cheap.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from pydantic import BaseModel

__all__ = ["ProgressCallback", "Runner", "System", "animate_swarm"]

ProgressCallback = Callable[[float, float], None]


@dataclass(frozen=True)
class Runner:
    """How one kind of scenario is checked, simulated and plotted."""

    check: Callable[[BaseModel], None]  # every check that needs more than the schema
    simulate: Callable[[BaseModel, ProgressCallback | None], tuple[object, dict]]
    plot: Callable[[BaseModel, object, Path], None]  # PNG plots of (scenario, result) into a folder
    horizon: Callable[[BaseModel], float]  # simulated seconds, for the progress bar
    read: Callable[[Path], object]  # the result container from a run folder's trace.npz
    animate: Callable[[object, Path], None] | None = None  # an animation, if the kind has one
    note: Callable[[BaseModel], str | None] | None = None  # said before the run, if anything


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


def animate_swarm(result, folder: Path) -> None:
    """The top-view GIF of a swarm mission, `Runner.animate` of both swarm systems (matplotlib
    imported only when asked for)."""
    from mascot.plots.animation import save_mission_gif

    save_mission_gif(result, folder / "mission.gif")
