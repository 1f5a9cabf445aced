"""Target areas and bandwidth fields (later: load/PV/wind profiles)."""
