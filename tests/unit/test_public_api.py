"""The top-level public API is small and exactly what `__all__` says."""

import importlib
import pkgutil
import tomllib
from pathlib import Path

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
        "metrics",
        "plots",
        "scenarios",
        "apps",
        "benchmarks",
        "run",
        "runtime",
        "specs",
        "swarm",
        "seeds",
        "systems",
        "testing",
    }
    assert public <= set(mascot.__all__)
    # ... and every name it promises is there (`from mascot import *` would fail otherwise).
    assert all(hasattr(mascot, name) for name in mascot.__all__)


def test_version_is_the_one_in_pyproject():
    pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
    with pyproject.open("rb") as fh:
        assert mascot.__version__ == tomllib.load(fh)["project"]["version"]


def test_no_module_lists_a_name_it_does_not_define():
    """A renamed function left in `__all__` breaks `import *` and the API docs."""
    stale, checked = {}, set()
    for info in pkgutil.walk_packages(mascot.__path__, "mascot."):
        module = importlib.import_module(info.name)
        names = getattr(module, "__all__", ())
        if names:
            checked.add(info.name)
        missing = [n for n in names if not hasattr(module, n)]
        if missing:
            stale[info.name] = missing
    assert stale == {}
    # The walk reached the modules of every chapter (it is not vacuously empty).
    assert {
        "mascot.controllers.coverage_nmpc",
        "mascot.swarm.mission",
        "mascot.run.registry",
        "mascot.planners.grid_formation",
        "mascot.controllers.consensus",
        "mascot.systems.microgrid.plots",
    } <= checked
