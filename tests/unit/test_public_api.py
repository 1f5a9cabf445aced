"""The top-level public API is small and exactly what `__all__` says."""

import mascot


def test_top_level_all_is_exact():
    assert sorted(mascot.__all__) == ["ConfigError", "SolverFallbackWarning", "__version__"]
    public = {n for n in dir(mascot) if not n.startswith("_")} - {
        "errors",
        "models",
        "environment",
        "communication",
        "planners",
        "controllers",
        "simulation",
        "metrics",
        "plots",
        "scenarios",
        "apps",
        "testing",
    }
    assert public <= set(mascot.__all__)
