"""Thesis ch. 7: a grid formation of double integrators with the bounded-velocity law."""

from __future__ import annotations

from pathlib import Path

from mascot.specs.system import Runner, System
from mascot.systems.grid.result import GridResult
from mascot.systems.grid.schema import SwarmGridScenario

__all__ = ["SYSTEM"]


def _build(sc: SwarmGridScenario):
    from mascot.systems.grid.build import build_grid_mission

    return build_grid_mission(sc)


def _metrics(sc: SwarmGridScenario, result) -> dict:
    from mascot.systems.grid.metrics import grid_metrics

    return grid_metrics(result, sample_s=sc.metrics.sample_s)


def _plot(sc: SwarmGridScenario, result, folder: Path) -> None:
    from mascot.systems.grid.plots import save_grid_plots

    save_grid_plots(result, folder, sample_s=sc.metrics.sample_s)


SYSTEM = System(
    name="grid",
    chapter="7",
    schema=SwarmGridScenario,
    runner=Runner(
        _build,
        _metrics,
        _plot,
        result=GridResult,
    ),
    studies={
        "ch7": (
            "mascot.systems.grid.study:CH7",
            "grid formation, corner rules, rendezvous, vs ch. 4",
        ),
    },
)
