"""What a scenario file can describe (its `kind` and `strategy`), and the named scenarios.

`mascot run` dispatches on `kind` and, for swarms, `strategy`. Later chapters register their
scenario models here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import BaseModel

from mascot.errors import ConfigError
from mascot.scenarios.grid_schema import SwarmGridScenario
from mascot.scenarios.microgrid_schema import MicrogridScenario
from mascot.scenarios.schema import SwarmPathScenario

__all__ = ["EXPERIMENTS_DIR", "SCENARIO_MODELS", "named_scenarios", "scenario_model"]

# (kind, strategy) -> model; strategy None for kinds that have a single one.
SCENARIO_MODELS: dict[tuple[str, str | None], type[BaseModel]] = {
    ("swarm", "predefined_path"): SwarmPathScenario,
    ("swarm", "grid"): SwarmGridScenario,
    ("microgrid", None): MicrogridScenario,
}

# experiments/ at the repository root (the package is installed editable from it).
EXPERIMENTS_DIR = Path(__file__).resolve().parents[3] / "experiments"


def scenario_model(data: dict[str, Any]) -> type[BaseModel]:
    kinds = sorted({k for k, _ in SCENARIO_MODELS})
    kind = data.get("kind", "swarm")
    if kind == "comparison":
        raise ConfigError("kind: 'comparison' files are run with `mascot compare`")
    if kind not in kinds:
        raise ConfigError(f"kind: {kind!r} is not a scenario kind; allowed: {', '.join(kinds)}")
    strategies = sorted(s for k, s in SCENARIO_MODELS if k == kind and s is not None)
    if not strategies:
        return SCENARIO_MODELS[(kind, None)]
    strategy = data.get("strategy", strategies[0])
    if (kind, strategy) not in SCENARIO_MODELS:
        raise ConfigError(
            f"strategy: {strategy!r} is not a {kind} strategy; allowed: {', '.join(strategies)}"
        )
    return SCENARIO_MODELS[(kind, strategy)]


def named_scenarios(directory: Path = EXPERIMENTS_DIR) -> dict[str, Path]:
    """Scenario files shipped in experiments/, by name (file stem)."""
    return {p.stem: p for p in sorted(directory.glob("*.toml"))}
