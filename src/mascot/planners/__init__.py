"""Leader paths (later: the online lawnmower planner and grid-formation references)."""
