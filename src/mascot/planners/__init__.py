"""mascot.planners."""
