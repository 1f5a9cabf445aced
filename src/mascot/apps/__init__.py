"""mascot.apps."""
