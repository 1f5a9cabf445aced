"""The scenario files shipped with mascot (`mascot list`), and what a command-line scenario
argument names: a path, or the name of a shipped file."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from mascot.errors import ConfigError

__all__ = ["EXPERIMENTS_DIR", "find_scenario", "named_scenarios"]

# The shipped scenario files are package data (`experiments/` at the repository root links here),
# so they are found the same way from an editable and from a normal install.
EXPERIMENTS_DIR = Path(str(resources.files("mascot") / "experiments"))


def named_scenarios(directory: Path = EXPERIMENTS_DIR) -> dict[str, Path]:
    """Scenario files shipped in experiments/, by name (file stem)."""
    return {p.stem: p for p in sorted(directory.glob("*.toml"))}


def find_scenario(name_or_path: str | Path) -> Path:
    """The file a command-line scenario argument means: an existing path, else the shipped
    scenario of that name (`mascot list`); a path that does not exist is returned as given
    (reading it reports it missing)."""
    path = Path(name_or_path)
    if path.exists() or path.suffix == ".toml" or len(path.parts) > 1:
        return path
    shipped = named_scenarios()
    if str(name_or_path) in shipped:
        return shipped[str(name_or_path)]
    raise ConfigError(
        f"scenario {str(name_or_path)!r}: no such file and no shipped scenario of that name "
        f"(`mascot list` shows them)"
    )
