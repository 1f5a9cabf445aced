"""mascot.metrics."""
