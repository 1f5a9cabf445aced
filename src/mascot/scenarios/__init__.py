"""mascot.scenarios."""
