"""Read a scenario file, apply `--set a.b=value` overrides, validate it against a model,
write it back resolved.

Every failure is a `ConfigError` with one line that names the key and what is allowed. Which
model a file's `kind` selects is `mascot.run.scenarios` (it knows every system).
"""

from __future__ import annotations

import json
import re
import tomllib
import typing
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import BaseModel, ValidationError

from mascot.errors import ConfigError
from mascot.scenarios.files import read_text_file

__all__ = [
    "apply_overrides",
    "format_errors",
    "set_keys",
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


def _members(annotation: Any) -> Iterator[type[BaseModel]]:
    """The model classes of a (possibly Annotated, Optional) union annotation."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        yield annotation
    for arg in typing.get_args(annotation):
        yield from _members(arg)


def _kinds_of(model: type[BaseModel], keys: list[str]) -> dict[str, set[str]]:
    """{kind: its keys} of each member of the discriminated union (on `kind`) at the dotted
    `keys` of `model`; {} if there is none there."""
    node: type[BaseModel] | None = model
    members: list[type[BaseModel]] = []
    for part in keys:
        field = node.model_fields.get(part) if node is not None else None
        if field is None:
            return {}
        members = list(_members(field.annotation))
        node = members[0] if len(members) == 1 else None
    return {
        m.model_fields["kind"].default: set(m.model_fields)
        for m in members
        if "kind" in m.model_fields
    }


def _foreign_keys(err: ValidationError, data: dict[str, Any], model: type[BaseModel]):
    """Unknown keys that belong to another kind of their section (`path.x_start_m` left over
    after `--set path.kind="road"`): {(section, kind, their kind): keys}, and the errors
    that are not those."""
    grouped: dict[tuple[str, str, str], list[str]] = {}
    rest = []
    for error in err.errors():
        loc = [str(p) for p in error["loc"]]
        section = _key_path(error["loc"][:-2], data).split(".") if len(loc) > 2 else []
        kinds = _kinds_of(model, section) if error["type"] == "extra_forbidden" else {}
        kind, key = (loc[-2], loc[-1]) if len(loc) >= 2 else ("", "")
        owners = [k for k, keys in kinds.items() if key in keys and k != kind]
        if kind in kinds and owners:
            grouped.setdefault((".".join(section), kind, owners[0]), []).append(key)
        else:
            rest.append(error)
    return grouped, rest


def format_errors(
    err: ValidationError, data: dict[str, Any], model: type[BaseModel] | None = None
) -> str:
    """Every validation error of `err` on one line, each naming its dotted key; keys left
    over from another kind of their section (`model`'s unions) are named as such, once."""
    grouped, rest = _foreign_keys(err, data, model) if model else ({}, err.errors())
    said = [
        f"{section}.kind = {kind!r} has no {', '.join(keys)}: they are keys of {section}.kind "
        f"= {theirs!r}; remove them, or keep {section}.kind = {theirs!r}"
        for (section, kind, theirs), keys in grouped.items()
    ]
    return "; ".join(dict.fromkeys([*said, *(_one_error(e, data) for e in rest)]))


def validate(
    model: type[BaseModel],
    data: dict[str, Any],
    *,
    base_dir: Path | None = None,
    set_keys: frozenset[str] = frozenset(),
):
    """Validate TOML data into `model` with strict types, or raise a one-line ConfigError.

    Strict means a boolean is not a number, 5.0 is not a count and "yes" is not a boolean;
    the data goes through JSON so TOML arrays fill tuple fields. Non-finite numbers are
    rejected by the models themselves (`allow_inf_nan=False`). The validators see `base_dir`
    (the scenario file's folder) and `set_keys` (the dotted keys given with --set, whose
    relative paths are the current directory's) in their context.
    """
    context = {"base_dir": base_dir, "set_keys": set_keys}
    try:
        text = json.dumps(data, default=str)  # TOML dates become strings (and are then refused)
        return model.model_validate_json(text, strict=True, context=context)
    except ValidationError as err:
        raise ConfigError(format_errors(err, data, model)) from None


def read_toml(path: Path, what: str = "scenario file") -> dict[str, Any]:
    """The table of a TOML file; ConfigError if it cannot be read as UTF-8 TOML (see
    `read_text_file`: a FIFO or a device is refused before it is opened)."""
    text = read_text_file(path, what, max_bytes=MAX_TOML_BYTES)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{what} {str(path)!r}: invalid TOML ({err})") from None


def set_keys(overrides: list[str] | None) -> frozenset[str]:
    """The dotted keys of --set overrides."""
    return frozenset(item.partition("=")[0].strip() for item in overrides or [])


def load_as(model: type[BaseModel], path: str | Path, overrides: list[str] | None = None):
    """Read, override and validate a TOML file as `model` (a system reading its own files)."""
    path = Path(path)
    data = apply_overrides(read_toml(path), overrides or [])
    return validate(model, data, base_dir=path.parent, set_keys=set_keys(overrides))


def scenario_to_toml(scenario: BaseModel) -> str:
    """The fully resolved scenario (every default filled in) as TOML: it rebuilds the run."""
    data = scenario.model_dump(mode="json", exclude_none=True)
    return tomli_w.dumps(data)
