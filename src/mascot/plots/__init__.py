"""mascot.plots."""
