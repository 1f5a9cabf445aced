"""What a scenario file can describe (its `kind` and `strategy`), and the named scenarios.

`mascot run` dispatches on `kind` and, for swarms, `strategy`: the keys of the systems in
`systems.registry.SYSTEMS`.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from mascot.errors import ConfigError
from mascot.systems.registry import SYSTEMS

__all__ = [
    "DEFAULT_STRATEGY",
    "EXPERIMENTS_DIR",
    "FILE_COMMANDS",
    "SCENARIO_MODELS",
    "find_scenario",
    "named_scenarios",
    "scenario_model",
]

# (kind, strategy) -> model; strategy None for kinds that have a single one.
SCENARIO_MODELS: dict[tuple[str, str | None], type[BaseModel]] = {
    system.key: system.schema for system in SYSTEMS
}
# Files that are not one scenario, and the command that runs them.
FILE_COMMANDS: dict[str, str] = {"comparison": "compare", "sweep": "sweep"}
# The strategy a file of a kind with several strategies gets when it names none.
DEFAULT_STRATEGY: dict[str, str] = {"swarm": "predefined_path"}

# The shipped scenario files are package data (`experiments/` at the repository root links here),
# so they are found the same way from an editable and from a normal install.
EXPERIMENTS_DIR = Path(str(resources.files("mascot") / "experiments"))


def scenario_model(data: dict[str, Any]) -> type[BaseModel]:
    """The model a scenario's `kind` (required) and `strategy` (DEFAULT_STRATEGY) select."""
    kinds = sorted({k for k, _ in SCENARIO_MODELS})
    if "kind" not in data:
        raise ConfigError(
            f"kind: missing; a scenario file states what it describes, one of "
            f"{', '.join(repr(k) for k in kinds)} (or 'comparison' for `mascot compare`, "
            "'sweep' for `mascot sweep`)"
        )
    kind = data["kind"]
    if isinstance(kind, str) and kind in FILE_COMMANDS:
        raise ConfigError(f"kind: {kind!r} files are run with `mascot {FILE_COMMANDS[kind]}`")
    if not isinstance(kind, str) or kind not in kinds:
        raise ConfigError(f"kind: {kind!r} is not a scenario kind; allowed: {', '.join(kinds)}")
    strategies = sorted(s for k, s in SCENARIO_MODELS if k == kind and s is not None)
    if not strategies:
        return SCENARIO_MODELS[(kind, None)]
    strategy = data.get("strategy", DEFAULT_STRATEGY[kind])
    if (kind, strategy) not in SCENARIO_MODELS:
        raise ConfigError(
            f"strategy: {strategy!r} is not a {kind} strategy; allowed: {', '.join(strategies)}"
        )
    return SCENARIO_MODELS[(kind, strategy)]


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
