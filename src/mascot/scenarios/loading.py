"""Read a scenario file, apply `--set a.b=value` overrides, validate, write it back resolved.

Every failure is a `ConfigError` with one line that names the key and what is allowed.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import BaseModel, ValidationError

from mascot.errors import ConfigError
from mascot.scenarios.registry import scenario_model

__all__ = ["apply_overrides", "load_scenario", "parse_scenario", "scenario_to_toml"]


def _parse_value(text: str) -> Any:
    """A TOML value (number, bool, string, array, inline table); bare words become strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Return a copy of `data` with each "a.b.c=value" override set (value parsed as TOML)."""
    out = _deep_copy(data)
    for item in overrides:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key or any(not part for part in key.split(".")):
            raise ConfigError(
                f"--set {item!r}: expected KEY=VALUE with a dotted key, e.g. swarm.n_agents=6"
            )
        node = out
        parts = key.split(".")
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ConfigError(f"--set {key}: {part!r} is a value, not a table")
            node = child
        node[parts[-1]] = _parse_value(value.strip())
    return out


def _deep_copy(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _deep_copy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_deep_copy(v) for v in data]
    return data


def _key_path(loc: tuple, data: Any) -> str:
    """Dotted key of an error location, without the union tags pydantic inserts."""
    parts, node = [], data
    for part in loc:
        if isinstance(node, dict) and part not in node and node.get("kind", "sine") == part:
            continue  # tag of a discriminated union (e.g. path.kind = "sine")
        parts.append(str(part))
        node = node.get(part) if isinstance(node, dict) else None
    return ".".join(parts)


def _format_error(err: ValidationError, data: dict[str, Any]) -> str:
    first = err.errors()[0]
    loc = _key_path(first["loc"], data)
    msg = first["msg"].removeprefix("Value error, ")
    value = first.get("input")
    shown = "" if isinstance(value, dict) or first["type"] == "missing" else f" (got {value!r})"
    if first["type"] == "extra_forbidden":
        msg = "unknown key (check the spelling; docs/scenarios.md lists every key)"
    elif first["type"] == "union_tag_invalid":
        ctx = first.get("ctx", {})
        loc = f"{loc}.{ctx.get('discriminator', 'kind').strip(chr(39))}"
        msg, shown = f"must be one of {ctx.get('expected_tags')}", f" (got {ctx.get('tag')!r})"
    elif first["type"] == "value_error" and (field := re.match(r"^([\w.]+): (.*)$", msg)):
        # Cross-field checks name their field first: "nc: must be <= np (5), got 7".
        name, msg = field.groups()
        loc = name if "." in name else ".".join(p for p in (loc, name) if p)
        shown = ""
    more = len(err.errors()) - 1
    tail = f" [+{more} more error{'s' if more > 1 else ''}]" if more else ""
    return f"{loc or 'scenario'}: {msg}{shown}{tail}"


def parse_scenario(data: dict[str, Any], *, base_dir: Path | None = None) -> BaseModel:
    """Validate a scenario dictionary into the model its `kind`/`strategy` select.

    `base_dir` is the folder relative data-file paths in the scenario are resolved against.
    """
    model = scenario_model(data)
    try:
        return model.model_validate(data, context={"base_dir": base_dir})
    except ValidationError as err:
        raise ConfigError(_format_error(err, data)) from None


def read_toml(path: Path, what: str = "scenario file") -> dict[str, Any]:
    """The table of a TOML file; ConfigError if it is missing or not valid TOML."""
    if not path.is_file():
        raise ConfigError(f"{what} {str(path)!r}: not found")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{what} {str(path)!r}: invalid TOML ({err})") from None


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> BaseModel:
    """Read, override and validate a TOML scenario file."""
    path = Path(path)
    data = read_toml(path)
    return parse_scenario(apply_overrides(data, overrides or []), base_dir=path.parent)


def scenario_to_toml(scenario: BaseModel) -> str:
    """The fully resolved scenario (every default filled in) as TOML: it rebuilds the run."""
    data = scenario.model_dump(mode="json", exclude_none=True)
    return tomli_w.dumps(data)
