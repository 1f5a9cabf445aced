"""Admissible grid configurations, Definition 1 (Sec. 7.2)."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mascot.errors import ConfigError
from mascot.planners.grid_formation import check_admissible, required_neighbours


def test_three_by_three_and_the_issue_example_are_admissible():
    square = [(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)]
    assert check_admissible(square)[0] == (0, 0)
    assert len(check_admissible([[0, 0], [0, 1], [0, -1], [1, 0], [-1, 0], [1, 1], [0, 2]])) == 7


@pytest.mark.parametrize(
    ("cells", "words"),
    [
        ([(0, 0), (1, 1)], ["(1, 1)", "(0, 1)", "(1, 0)", "rule 2"]),
        ([(0, 0), (0, -1), (1, -1)], ["(1, -1)", "missing (1, 0)", "rule 3"]),
        ([(0, 0), (-1, 0), (-1, -1)], ["(-1, -1)", "missing (0, -1)", "rule 4"]),
        ([(0, 0), (-1, 0), (-1, 1)], ["(-1, 1)", "missing (0, 1)", "rule 5"]),
        ([(0, 0), (0, 2)], ["(0, 2)", "missing (0, 1)", "rule 1"]),
        ([(0, 1)], ["(0, 0)"]),
        ([(0, 0), (0, 1), (0, 1)], ["listed twice"]),
    ],
)
def test_bad_configurations_name_the_missing_neighbour(cells, words):
    with pytest.raises(ConfigError) as err:
        check_admissible(cells)
    for w in words:
        assert w in str(err.value)


@pytest.mark.parametrize(
    ("cell", "rule", "needs"),
    [
        ((0, 2), 1, {(0, 1)}),
        ((0, -2), 1, {(0, -1)}),
        ((3, 0), 1, {(2, 0)}),
        ((-3, 0), 1, {(-2, 0)}),
        ((2, 3), 2, {(1, 3), (2, 2)}),
        ((2, -3), 3, {(1, -3), (2, -2)}),
        ((-2, -3), 4, {(-1, -3), (-2, -2)}),
        # Rule 5 as corrected: the thesis' (-p, j + 1) would be (-2, 4), away from the axis.
        ((-2, 3), 5, {(-1, 3), (-2, 2)}),
        ((0, 0), 0, set()),
    ],
)
def test_required_neighbours_are_the_ones_towards_the_axes(cell, rule, needs):
    got_rule, got = required_neighbours(cell)
    assert (got_rule, set(got)) == (rule, needs)


def closed_towards_the_leader(cells) -> bool:
    """Definition 1 restated without its rules: a cell's neighbours towards the axes are in the
    grid, recursively, iff the whole rectangle between it and the leader (its own quadrant,
    axes included) is."""
    return all(
        (i2, j2) in cells
        for i, j in cells
        for i2 in range(min(0, i), max(0, i) + 1)
        for j2 in range(min(0, j), max(0, j) + 1)
    )


@given(st.sets(st.tuples(st.integers(-3, 3), st.integers(-3, 3)), max_size=20))
def test_admissible_exactly_when_every_rectangle_to_the_leader_is_filled(extra):
    """check_admissible against an independent characterisation, on random sets (mostly not
    admissible) and on unions of rectangles to the leader (always admissible)."""
    for cells in (
        {(0, 0)} | extra,
        {
            (a, b)
            for i, j in extra
            for a in range(min(0, i), max(0, i) + 1)
            for b in range(min(0, j), max(0, j) + 1)
        }
        | {(0, 0)},
    ):
        if closed_towards_the_leader(cells):
            assert set(check_admissible(cells)) == cells
        else:
            with pytest.raises(ConfigError, match="missing"):
                check_admissible(cells)
