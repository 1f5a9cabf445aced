"""mascot.environment."""
