"""Target areas, bandwidth fields and the microgrid's load/PV/wind profiles."""
