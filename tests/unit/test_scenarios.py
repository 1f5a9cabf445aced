"""Scenario loading: what a file must state, what it may leave out, strict types."""

import pytest

from mascot.errors import ConfigError
from mascot.scenarios.loading import parse_scenario
from mascot.scenarios.registry import DEFAULT_STRATEGY, find_scenario, named_scenarios
from mascot.systems.grid.schema import SwarmGridScenario
from mascot.systems.microgrid.schema import MicrogridScenario
from mascot.systems.path_nmpc.schema import SwarmPathScenario


def test_a_swarm_file_without_strategy_is_the_predefined_path_one():
    assert DEFAULT_STRATEGY == {"swarm": "predefined_path"}
    assert type(parse_scenario({"kind": "swarm"})) is SwarmPathScenario
    assert type(parse_scenario({"kind": "swarm", "strategy": "grid"})) is SwarmGridScenario
    assert type(parse_scenario({"kind": "microgrid"})) is MicrogridScenario


@pytest.mark.parametrize("data", [{}, {"name": "x", "swarm": {"n_agents": 3}}])
def test_kind_is_required(data):
    with pytest.raises(ConfigError, match="^kind: missing"):
        parse_scenario(data)


def test_every_error_is_reported_on_one_line():
    with pytest.raises(ConfigError) as err:
        parse_scenario({"kind": "swarm", "nmpc": {"np": 0, "nc": True}, "camera": {"x": 1}})
    line = str(err.value)
    assert "\n" not in line and "more error" not in line
    for key in ("nmpc.np", "nmpc.nc", "camera.x"):
        assert key in line


@pytest.mark.parametrize(
    ("section", "key", "value"),
    [
        ("swarm", "n_agents", True),  # a boolean is not a count
        ("swarm", "n_agents", 5.0),  # nor is a float
        ("simulation", "ts_s", False),
        ("simulation", "max_time_s", float("inf")),
        ("output", "plots", 1),  # an integer is not a boolean
        ("output", "plots", "yes"),
    ],
)
def test_types_are_strict(section, key, value):
    with pytest.raises(ConfigError, match=f"{section}.{key}"):
        parse_scenario({"kind": "swarm", section: {key: value}})


def test_a_shipped_name_resolves_and_a_path_stays_a_path(tmp_path):
    assert find_scenario("ch4_sine_n5") == named_scenarios()["ch4_sine_n5"]
    assert (
        find_scenario(tmp_path / "mine.toml") == tmp_path / "mine.toml"
    )  # missing: reported later
    with pytest.raises(ConfigError, match="no shipped scenario"):
        find_scenario("ch4_nope")
