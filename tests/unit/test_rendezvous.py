"""Rendezvous into the grid: optimal-transport assignment and its separation guarantee."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.errors import ConfigError
from mascot.planners.rendezvous import (
    RendezvousLines,
    assign_cells,
    guaranteed_separation,
    random_start,
)

points = st.integers(2, 6).flatmap(
    lambda n: st.tuples(
        st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50)), min_size=n, max_size=n),
        st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50)), min_size=n, max_size=n),
    )
)


def cost(a, b, order):
    return float(np.sum((a[order] - b) ** 2))


@given(points)
def test_assignment_is_optimal(pair):
    a, b = (np.array(p) for p in pair)
    best = min(cost(a, b, list(p)) for p in itertools.permutations(range(len(a))))
    assert cost(a, b, assign_cells(a, b)) == pytest.approx(best, rel=1e-9, abs=1e-9)


@settings(max_examples=200)
@given(points, st.floats(0.0, 1.0))
def test_synchronised_lines_keep_the_guaranteed_separation(pair, s):
    a, b = (np.array(p) for p in pair)
    a = a[assign_cells(a, b)]
    bound = guaranteed_separation(a, b)
    xy = a + s * (b - a)
    dist = np.linalg.norm(xy[:, None] - xy[None], axis=-1)[np.triu_indices(len(a), 1)]
    assert dist.min() >= bound * (1 - 1e-9) - 1e-9


def test_guaranteed_separation_is_reached_by_crossing_lines():
    """Two agents 4 m apart go to cells 4 m apart in the perpendicular direction (an optimal
    assignment: both cost 16 m^2), so (a_i - a_j) . (b_i - b_j) = 0 and the bound D / sqrt(2)
    is attained halfway: it is tight, not just safe."""
    a = np.array([[0.0, 0.0], [4.0, 0.0]])
    b = np.array([[2.0, -2.0], [2.0, 2.0]])
    bound = guaranteed_separation(a, b)
    assert bound == pytest.approx(4.0 / np.sqrt(2.0), abs=1e-12)  # 2.83 m
    s = np.linspace(0.0, 1.0, 1001)[:, None, None]
    xy = a + s * (b - a)
    gap = np.linalg.norm(xy[:, 0] - xy[:, 1], axis=-1)
    assert gap.min() == pytest.approx(bound, abs=1e-9)  # at s = 1/2
    # The closer of the two pairs sets it: cells only 3 m apart give 3 / sqrt(2).
    assert guaranteed_separation(a, np.array([[0.0, 5.0], [3.0, 5.0]])) == pytest.approx(
        3.0 / np.sqrt(2.0), abs=1e-12
    )


def test_reference_moves_the_longest_line_at_the_given_speed():
    a, b = np.array([[0.0, 0.0], [0.0, 10.0]]), np.array([[20.0, 0.0], [0.0, 15.0]])
    lines = RendezvousLines(a, b, speed_mps=0.5)
    r1 = lines.point(1.0)
    assert np.linalg.norm(r1[0] - a[0]) == pytest.approx(0.5)
    assert np.linalg.norm(r1[1] - a[1]) == pytest.approx(0.125)  # same s = 1/40
    np.testing.assert_array_equal(lines.point(1.0, 1), r1[1])  # one agent's own row
    assert lines.duration_s == pytest.approx(40.0)  # 20 m at 0.5 m/s
    np.testing.assert_allclose(lines.point(1e3), b)


def test_random_start_keeps_its_separation_and_fails_clearly():
    p = random_start(np.random.default_rng(1), np.zeros(2), 9, box_m=60, min_separation_m=6)
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)[np.triu_indices(9, 1)]
    assert d.min() >= 6 and np.abs(p).max() <= 30
    with pytest.raises(ConfigError, match="grid.start_box_m"):
        random_start(np.random.default_rng(1), np.zeros(2), 9, box_m=5, min_separation_m=6)
