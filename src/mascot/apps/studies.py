"""The studies `mascot reproduce` knows: name -> where its plan lives, and what it shows.

Kept apart from the study modules (which import the whole simulation stack) so that the CLI
can list the studies in its help without importing them. Adding a study is one line here and
a module defining a `Reproduction` (see `mascot.apps.reproduce`).
"""

from __future__ import annotations

import importlib

__all__ = ["STUDIES", "load_study"]

# name -> ("module:attribute" of its Reproduction, one-line description)
STUDIES: dict[str, tuple[str, str]] = {
    "ch4": ("mascot.apps.reproduce_ch4:CH4", "Tables 4.2, 4.3, leader speed vs eta, safety"),
    "ch4-backends": ("mascot.apps.reproduce_ch4:BACKENDS", "RTI vs converged NMPC closed loops"),
    "ch7": ("mascot.apps.reproduce_ch7:CH7", "grid formation, corner rules, rendezvous, vs ch. 4"),
    "ch8": ("mascot.apps.reproduce_ch8:CH8", "Examples 1-3, sensors, bus-voltage loop"),
}


def load_study(name: str):
    """The `Reproduction` registered under `name`."""
    module, _, attribute = STUDIES[name][0].partition(":")
    return getattr(importlib.import_module(module), attribute)
