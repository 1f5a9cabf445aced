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


def test_required_neighbours_point_towards_the_axes():
    for cell in [(2, 3), (2, -3), (-2, -3), (-2, 3)]:
        _, needs = required_neighbours(cell)
        for n in needs:
            assert abs(n[0]) + abs(n[1]) == abs(cell[0]) + abs(cell[1]) - 1


@given(st.sets(st.tuples(st.integers(-3, 3), st.integers(-3, 3)), max_size=20))
def test_any_grown_configuration_is_admissible(extra):
    """Growing a grid cell by cell, adding only cells whose neighbours exist, stays admissible;
    and every admissible grid can drop its outermost cell and stay admissible."""
    cells = {(0, 0)}
    for c in sorted(extra, key=lambda c: abs(c[0]) + abs(c[1])):
        if all(n in cells for n in required_neighbours(c)[1]):
            cells.add(c)
    assert set(check_admissible(cells)) == cells
    outer = max(cells, key=lambda c: (abs(c[0]) + abs(c[1]), c))
    if outer != (0, 0):
        check_admissible(cells - {outer})
