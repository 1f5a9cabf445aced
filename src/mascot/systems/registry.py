"""The one list of thesis systems. Adding a system is a folder under `systems/` exporting a
`System`, and one entry here."""

from __future__ import annotations

from mascot.systems import System
from mascot.systems.et_dmpc import SYSTEM as ET_DMPC
from mascot.systems.grid import SYSTEM as GRID
from mascot.systems.microgrid import SYSTEM as MICROGRID
from mascot.systems.online_planner import SYSTEM as ONLINE_PLANNER
from mascot.systems.path_nmpc import SYSTEM as PATH_NMPC

__all__ = ["SYSTEMS"]

SYSTEMS: tuple[System, ...] = (PATH_NMPC, ONLINE_PLANNER, ET_DMPC, GRID, MICROGRID)
