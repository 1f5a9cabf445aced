"""Scenario files as `mascot run` reads them: the model a file's `kind` and `strategy` select
(from the systems of `mascot.run.registry`), then validated with its overrides.

Reading TOML, `--set` overrides and validating against a given model are
`mascot.scenarios.loading`; this adds the dispatch over every system.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import BaseModel

from mascot.errors import ConfigError
from mascot.run.registry import SCENARIO_MODELS
from mascot.scenarios.loading import apply_overrides, read_toml, set_keys, validate

__all__ = [
    "DEFAULT_STRATEGY",
    "FILE_COMMANDS",
    "load_scenario",
    "parse_scenario",
    "scenario_model",
]

# Files that are not one scenario, and the command that runs them.
FILE_COMMANDS: dict[str, str] = {"comparison": "compare", "sweep": "sweep"}
# The strategy a file of a kind with several strategies gets when it names none.
DEFAULT_STRATEGY: dict[str, str] = {"swarm": "predefined_path"}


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
    if not isinstance(strategy, str) or (kind, strategy) not in SCENARIO_MODELS:
        raise ConfigError(
            f"strategy: {strategy!r} is not a {kind} strategy; allowed: {', '.join(strategies)}"
        )
    return SCENARIO_MODELS[(kind, strategy)]


def parse_scenario(
    data: dict[str, Any],
    *,
    base_dir: Path | None = None,
    set_keys: frozenset[str] = frozenset(),
) -> BaseModel:
    """Validate a scenario dictionary into the model its `kind`/`strategy` select.

    `base_dir` is the folder relative data-file paths in the scenario are resolved against,
    but those of `set_keys` (given on the command line), which are the current directory's.
    """
    return validate(scenario_model(data), data, base_dir=base_dir, set_keys=set_keys)


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> BaseModel:
    """Read, override and validate a TOML scenario file."""
    path = Path(path)
    data = apply_overrides(read_toml(path), overrides or [])
    return parse_scenario(data, base_dir=path.parent, set_keys=set_keys(overrides))
