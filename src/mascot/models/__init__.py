"""mascot.models."""
