"""Every key of every scenario kind, walked from the schema: `mascot validate` either calls a
value valid, and then the run starts, or refuses it in one line (exit 2), with no traceback,
no warning and nothing written, within 10 s.

The walk takes each leaf of a shipped scenario's validated model (None-valued optional keys
included, the first element of every list and of every list of tables) and tries the values
the issue names: 0, -1, 1e-308, 1e308, a huge integer, a wrong type (a table) and a string.
A valid case is then built as `mascot run` builds it and flown for a few control steps (the
microgrid: its first chunk), so "valid" is held to "will start". A hypothesis test then draws
any number, string or list for any key of the same scenarios.
"""

from __future__ import annotations

import contextlib
import dataclasses
import re
import time
import tomllib
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from mascot.run.registry import runner_for
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.scenarios.loading import scenario_to_toml
from mascot.swarm.mission import Mission

# One file per system and per variant its schema switches on (path kind, plant).
KINDS = {
    "ch4-sine": "ch4_sine_n3",
    "ch4-road": "ch4_road_n3",
    "ch5-online": "ch5_rect_n3",
    "ch6-lawnmower": "ch6_expA_n5",
    "ch6-figure-eight": "ch6_expC_n5",
    "ch7-grid": "ch7_grid_n9",
    "ch8-ideal": "ch8_example2_mode4",
    "ch8-converter": "ch8_example3_converter",
}
VALUES: tuple[Any, ...] = (0, -1, 1e-308, 1e308, 10**30, {"x": 1}, "x")
SECONDS = 10.0  # the most a case may take, the few steps of a valid one included
STEPS = 3  # control steps a valid swarm case flies
ERROR_LINE = re.compile(r"error: [\w.\-\[\]]+[ :]")  # "error: key: ..." or "error: key (...)"

Key = tuple[str | int, ...]


def _walk(model: BaseModel, prefix: Key = ()) -> Iterator[Key]:
    """Every leaf key of a validated scenario, as a path into its TOML tables."""
    for name, field in type(model).model_fields.items():
        key, value = (*prefix, field.alias or name), getattr(model, name)
        if isinstance(value, BaseModel):
            yield from _walk(value, key)
            continue
        yield key
        if isinstance(value, list) and value:
            if isinstance(value[0], BaseModel):
                yield from _walk(value[0], (*key, 0))
            elif isinstance(value[0], list | tuple) and value[0]:
                yield (*key, 0, 0)
            else:
                yield (*key, 0)


def _base(name: str) -> tuple[dict, list[Key]]:
    sc = load_scenario(EXPERIMENTS_DIR / f"{name}.toml")
    return tomllib.loads(scenario_to_toml(sc)), list(_walk(sc))


def _with(data: dict, key: Key, value: Any) -> dict:
    """A deep copy of `data` with `key` set (tables created where the key was None)."""
    data = tomllib.loads(tomli_w.dumps(data))
    node: Any = data
    for part in key[:-1]:
        node = node.setdefault(part, {}) if isinstance(part, str) else node[part]
    node[key[-1]] = value
    return data


def _tree(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")}


class _Started(Exception):
    """Raised from the progress callback: the run has made its first simulated chunk."""


def _fly_a_few_steps(path: Path) -> None:
    """Build the scenario as `mascot run` does and fly STEPS control steps (a microgrid: up
    to its first progress report); nothing is written."""
    sc = load_scenario(path)
    built = runner_for(sc).build(sc)
    if isinstance(built, Mission):
        built = dataclasses.replace(built, steps=min(built.steps, STEPS))

    def started(done: float, total: float) -> None:
        raise _Started

    with contextlib.suppress(_Started):
        built.run(started)


def _try(mascot_here, folder: Path, data: dict, what: str) -> None:
    """The one property: valid and starts, or one line, exit 2; never a traceback, a warning,
    a written file or more than SECONDS."""
    path = folder / "case.toml"
    try:
        path.write_text(tomli_w.dumps(data))
    except (TypeError, ValueError):
        return  # not expressible in TOML (tomli_w refuses it): no user can write it
    before = _tree(folder)
    start = time.perf_counter()
    proc = mascot_here("validate", path.name, cwd=folder)  # its warnings land in its stderr
    if proc.returncode == 0:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            _fly_a_few_steps(path)
        said = [str(w.message) for w in caught]
        assert not said, f"{what}: warnings when it starts: {said}"
    took = time.perf_counter() - start
    assert took < SECONDS, f"{what}: took {took:.1f} s"
    assert _tree(folder) == before, f"{what}: wrote {_tree(folder) - before}"
    line = proc.stderr.strip()
    if proc.returncode == 0:
        assert "valid" in proc.stdout and line == "", f"{what}: {line}"
        return
    assert proc.returncode == 2, f"{what}: exit {proc.returncode}: {line}"
    assert proc.stdout == "", what
    assert "\n" not in line and ERROR_LINE.match(line), f"{what}: {line}"


@pytest.fixture(scope="module")
def warmed() -> None:
    """Each kind built and flown once, untimed: numba's first compilation of the microgrid
    loops (cached on disk after) and the NMPC's first solve are not the case's time."""
    for name in KINDS.values():
        _fly_a_few_steps(EXPERIMENTS_DIR / f"{name}.toml")


@pytest.mark.parametrize("name", list(KINDS.values()), ids=list(KINDS))
def test_every_key_valid_and_starting_or_refused_in_one_line(warmed, mascot_here, tmp_path, name):
    data, keys = _base(name)
    assert len(keys) > 40  # the walk reached the nested sections
    for key in keys:
        for value in VALUES:
            what = f"{name} {'.'.join(map(str, key))}={value!r}"
            _try(mascot_here, tmp_path, _with(data, key, value), what)


_KEYS = [(name, key) for name in KINDS.values() for key in _base(name)[1]]
_ANY = st.one_of(
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.floats(allow_nan=False, allow_infinity=False),
    st.booleans(),
    st.text(max_size=8),
    st.lists(st.floats(-1e6, 1e6), max_size=4),
)


@settings(
    max_examples=150,
    deadline=None,  # each case asserts its own SECONDS
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(case=st.sampled_from(_KEYS), value=_ANY)
def test_any_value_of_any_key_valid_and_starting_or_refused(
    warmed, mascot_here, tmp_path, case, value
):
    name, key = case
    data, _ = _base(name)
    _try(
        mascot_here,
        tmp_path,
        _with(data, key, value),
        f"{name} {'.'.join(map(str, key))}={value!r}",
    )
