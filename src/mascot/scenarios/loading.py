"""Read a scenario file, apply `--set a.b=value` overrides, validate it against a model,
write it back resolved.

Every failure is a `ConfigError` with one line that names the key and what is allowed. Which
model a file's `kind` selects is `mascot.run.scenarios` (it knows every system).
"""

from __future__ import annotations

import json
import re
import tomllib
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import BaseModel, ValidationError

from mascot.errors import ConfigError
from mascot.scenarios.files import read_text_file

__all__ = [
    "apply_overrides",
    "format_errors",
    "load_as",
    "read_toml",
    "scenario_to_toml",
    "validate",
]


# The largest scenario, sweep or comparison file read: the shipped ones are a few kB, and a
# road of 10,000 waypoints is about 0.3 MB; a 33 MB file took 160 s to parse before failing.
MAX_TOML_BYTES = 4 * 2**20


def _parse_value(item: str, text: str) -> Any:
    """A TOML value (number, bool, string, array, inline table); bare words become strings.
    One assignment per `--set`: a line break, or a second '=' outside a TOML value, is refused
    (TOML would read a second line as another key, and drop it)."""
    if "\n" in text or "\r" in text:
        raise ConfigError(
            f"--set {item!r}: the value holds a line break; give one KEY=VALUE per --set"
        )
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        if "=" in text:
            raise ConfigError(
                f"--set {item!r}: the value {text!r} holds a second '='; give one KEY=VALUE "
                "per --set (quote a string that contains '=')"
            ) from None
        return text


_DOTTED_KEY = re.compile(r"[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)*")


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Return a copy of `data` with each "a.b.c=value" override set (value parsed as TOML)."""
    out = _deep_copy(data)
    for item in overrides:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not _DOTTED_KEY.fullmatch(key):
            raise ConfigError(
                f"--set {item!r}: expected KEY=VALUE with a dotted key of letters, digits, '_' "
                "and '-', e.g. swarm.n_agents=6"
            )
        node = out
        parts = key.split(".")
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ConfigError(f"--set {key}: {part!r} is a value, not a table")
            node = child
        node[parts[-1]] = _parse_value(item, value.strip())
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


def _one_error(error: dict, data: dict[str, Any]) -> str:
    loc = _key_path(error["loc"], data)
    msg = error["msg"].removeprefix("Value error, ")
    value = error.get("input")
    shown = "" if isinstance(value, dict) or error["type"] == "missing" else f" (got {value!r})"
    if error["type"] == "extra_forbidden":
        msg = "unknown key (check the spelling; docs/scenarios.md lists every key)"
    elif error["type"] == "union_tag_invalid":
        ctx = error.get("ctx", {})
        loc = f"{loc}.{ctx.get('discriminator', 'kind').strip(chr(39))}"
        msg, shown = f"must be one of {ctx.get('expected_tags')}", f" (got {ctx.get('tag')!r})"
    elif error["type"] in ("int_type", "float_type") and isinstance(value, bool):
        msg = f"{msg}; true/false is not a number"
    elif error["type"] == "value_error" and (field := re.match(r"^([\w.\[\]]+): (.*)$", msg)):
        # Cross-field checks name their key first: "nc: must be <= np (5), got 7" or, from a
        # section's validator, the full key "grid.gamma_m: ...".
        name, msg = field.groups()
        loc = name if "." in name else ".".join(p for p in (loc, name) if p)
        shown = ""
    return f"{loc or 'scenario'}: {msg}{shown}"


def format_errors(err: ValidationError, data: dict[str, Any]) -> str:
    """Every validation error of `err` on one line, each naming its dotted key."""
    return "; ".join(dict.fromkeys(_one_error(e, data) for e in err.errors()))


def validate(model: type[BaseModel], data: dict[str, Any], *, base_dir: Path | None = None):
    """Validate TOML data into `model` with strict types, or raise a one-line ConfigError.

    Strict means a boolean is not a number, 5.0 is not a count and "yes" is not a boolean;
    the data goes through JSON so TOML arrays fill tuple fields. Non-finite numbers are
    rejected by the models themselves (`allow_inf_nan=False`).
    """
    try:
        text = json.dumps(data, default=str)  # TOML dates become strings (and are then refused)
        return model.model_validate_json(text, strict=True, context={"base_dir": base_dir})
    except ValidationError as err:
        raise ConfigError(format_errors(err, data)) from None


def read_toml(path: Path, what: str = "scenario file") -> dict[str, Any]:
    """The table of a TOML file; ConfigError if it cannot be read as UTF-8 TOML (see
    `read_text_file`: a FIFO or a device is refused before it is opened)."""
    text = read_text_file(path, what, max_bytes=MAX_TOML_BYTES)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{what} {str(path)!r}: invalid TOML ({err})") from None


def load_as(model: type[BaseModel], path: str | Path, overrides: list[str] | None = None):
    """Read, override and validate a TOML file as `model` (a system reading its own files)."""
    path = Path(path)
    data = apply_overrides(read_toml(path), overrides or [])
    return validate(model, data, base_dir=path.parent)


def scenario_to_toml(scenario: BaseModel) -> str:
    """The fully resolved scenario (every default filled in) as TOML: it rebuilds the run."""
    data = scenario.model_dump(mode="json", exclude_none=True)
    return tomli_w.dumps(data)
