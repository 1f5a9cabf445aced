"""mascot.simulation."""
