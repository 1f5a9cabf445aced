"""The one list of thesis systems, and what is read off it: the scenario models by (kind,
strategy), each scenario's runner, the studies of `mascot reproduce`.

Adding a system is a folder under `systems/` exporting a `SYSTEM` (`mascot.specs.system`),
and one entry in `SYSTEMS`. A system's heavy modules (and its study modules) are imported only
when used, so that the CLI can list everything in its help cheaply.
"""

from __future__ import annotations

import importlib

from pydantic import BaseModel

from mascot.specs.system import Runner, System
from mascot.systems.et_dmpc import SYSTEM as ET_DMPC
from mascot.systems.grid import SYSTEM as GRID
from mascot.systems.microgrid import SYSTEM as MICROGRID
from mascot.systems.online_planner import SYSTEM as ONLINE_PLANNER
from mascot.systems.path_nmpc import SYSTEM as PATH_NMPC

__all__ = ["RUNNERS", "SCENARIO_MODELS", "STUDIES", "SYSTEMS", "load_study", "runner_for"]

SYSTEMS: tuple[System, ...] = (PATH_NMPC, ONLINE_PLANNER, ET_DMPC, GRID, MICROGRID)

# (kind, strategy) -> model; strategy None for kinds that have a single one.
SCENARIO_MODELS: dict[tuple[str, str | None], type[BaseModel]] = {
    system.key: system.schema for system in SYSTEMS
}
RUNNERS: dict[type[BaseModel], Runner] = {system.schema: system.runner for system in SYSTEMS}
# name -> ("module:attribute" of its Reproduction, one-line description), from every system.
STUDIES: dict[str, tuple[str, str]] = {
    name: study for system in SYSTEMS for name, study in system.studies.items()
}


def runner_for(scenario: BaseModel) -> Runner:
    """The runner of a validated scenario's system."""
    return RUNNERS[type(scenario)]


def load_study(name: str):
    """The `Reproduction` registered under `name`."""
    module, _, attribute = STUDIES[name][0].partition(":")
    return getattr(importlib.import_module(module), attribute)
