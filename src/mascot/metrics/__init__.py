"""Pure functions of a result: coverage, efficiency, distances, solver statistics."""
