"""Scenario loading: what a file must state, what it may leave out, strict types; the area."""

import tomllib

import pytest
import shapely
from numpy.testing import assert_array_equal

from mascot.errors import ConfigError
from mascot.run.scenarios import DEFAULT_STRATEGY, parse_scenario
from mascot.scenarios.files import find_scenario, named_scenarios
from mascot.scenarios.loading import scenario_to_toml
from mascot.swarm.schema import AreaConfig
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


PENTAGON = [(0.0, 0.0), (160.0, 0.0), (160.0, 100.0), (80.0, 130.0), (0.0, 100.0)]


def test_the_rectangle_shorthand_is_the_polygon_of_its_four_corners():
    area = AreaConfig(width_m=30.0, height_m=20.0)
    assert area.vertices is None
    assert_array_equal(area.vertices_array, [[0, 0], [30, 0], [30, 20], [0, 20]])
    assert area.bounds == (0.0, 0.0, 30.0, 20.0)
    assert area.polygon.area == 600.0 and area.polygon.exterior.is_ccw


@pytest.mark.parametrize("order", [1, -1], ids=["ccw", "cw"])
def test_vertices_are_accepted_in_either_sense_and_read_counter_clockwise(order):
    area = AreaConfig(vertices=PENTAGON[::order])
    assert area.polygon.exterior.is_ccw
    assert area.polygon.equals(shapely.Polygon(PENTAGON))
    assert sorted(map(tuple, area.vertices_array.tolist())) == sorted(PENTAGON)
    assert area.bounds == (0.0, 0.0, 160.0, 130.0)


def test_a_non_convex_polygon_is_accepted():
    ell = [(0, 0), (20, 0), (20, 10), (10, 10), (10, 20), (0, 20)]
    assert AreaConfig(vertices=ell).polygon.area == 300.0


@pytest.mark.parametrize(
    ("area", "message"),
    [
        (
            {"vertices": [[0, 0], [1, 1]]},
            "area.vertices: a polygon needs at least 3 vertices, got 2",
        ),
        ({"vertices": [[0, 0], [1, 1], [1, 0], [0, 1]]}, "area.vertices: .*self-intersecting"),
        ({"vertices": [[0, 0], [1, 0], [2, 0]]}, "area.vertices: must enclose a positive area"),
        ({"vertices": [[0, 0], [1, 0], [0, 1]], "width_m": 5}, "area.vertices: .*not both"),
        ({"vertices": [[0, 0], [1, 0], [0, 1]], "height_m": 5}, "not both .*area.height_m"),
    ],
    ids=["two-vertices", "bow-tie", "zero-area", "with-width", "with-height"],
)
def test_bad_vertices_are_refused_naming_area_vertices(area, message):
    with pytest.raises(ConfigError, match=message) as err:
        parse_scenario({"kind": "swarm", "area": area})
    assert str(err.value).startswith("area.vertices: ")


def test_a_polygon_area_dumps_without_the_shorthand_and_validates_again():
    sc = parse_scenario({"kind": "swarm", "area": {"vertices": PENTAGON}})
    again = parse_scenario(tomllib.loads(scenario_to_toml(sc)))
    assert again.area == sc.area and "width_m" not in scenario_to_toml(sc)
