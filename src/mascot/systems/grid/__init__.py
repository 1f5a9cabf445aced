"""Thesis ch. 7: a grid formation of double integrators with the bounded-velocity law."""

from __future__ import annotations

from pathlib import Path

from mascot.specs.system import ProgressCallback, Runner, System
from mascot.systems.grid.result import GridResult
from mascot.systems.grid.schema import SwarmGridScenario

__all__ = ["SYSTEM"]


def _check(sc: SwarmGridScenario) -> None:
    from mascot.systems.grid.build import check_grid

    check_grid(sc)


def _simulate(sc: SwarmGridScenario, progress: ProgressCallback | None):
    from mascot.systems.grid.build import build_grid_mission
    from mascot.systems.grid.metrics import grid_metrics

    result = build_grid_mission(sc).run(progress)
    return result, grid_metrics(result, sample_s=sc.metrics.sample_s)


def _plot(sc: SwarmGridScenario, result, folder: Path) -> None:
    from mascot.systems.grid.plots import save_grid_plots

    save_grid_plots(result, folder, sample_s=sc.metrics.sample_s)


SYSTEM = System(
    name="grid",
    chapter="7",
    schema=SwarmGridScenario,
    runner=Runner(
        _check,
        _simulate,
        _plot,
        lambda sc: sc.simulation.max_time_s,
        result=GridResult,
    ),
    studies={
        "ch7": (
            "mascot.systems.grid.study:CH7",
            "grid formation, corner rules, rendezvous, vs ch. 4",
        ),
    },
)
