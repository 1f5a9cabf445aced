"""The studies `mascot reproduce` knows: name -> where its plan lives, and what it shows.

Kept apart from the study modules (which import the whole simulation stack) so that the CLI
can list the studies in its help without importing them. A system declares its studies in
`System.studies`: a module defining a `Reproduction` (see `mascot.apps.reproduce`), one line.
"""

from __future__ import annotations

import importlib

from mascot.systems.registry import SYSTEMS

__all__ = ["STUDIES", "load_study"]

# name -> ("module:attribute" of its Reproduction, one-line description), from every system.
STUDIES: dict[str, tuple[str, str]] = {
    name: study for system in SYSTEMS for name, study in system.studies.items()
}


def load_study(name: str):
    """The `Reproduction` registered under `name`."""
    module, _, attribute = STUDIES[name][0].partition(":")
    return getattr(importlib.import_module(module), attribute)
