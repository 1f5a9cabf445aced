"""Gaps in the footprints' union (detachments) and the circularity parameter (7.39)."""

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.metrics.formation import circularity, coverage_gaps
from mascot.models.camera import footprint_polygons

AP = 90.0  # aperture: half side = altitude


def one(*squares):
    """A single sample of squares given as (x, y, half side)."""
    return np.array([squares], dtype=float)


@pytest.mark.parametrize(
    ("squares", "disconnected", "hole"),
    [
        ([(0, 0, 1), (1.5, 0, 1)], False, False),  # overlapping
        ([(0, 0, 1), (2, 0, 1)], True, False),  # touching: no area to stitch over
        ([(0, 0, 1), (2, 2, 1)], True, False),  # corner contact only
        ([(0, 0, 1), (5, 0, 1)], True, False),
        # eight squares in a ring around an empty centre: connected, with a hole
        (
            [(1.9 * j, 1.9 * i, 1) for i in (-1, 0, 1) for j in (-1, 0, 1) if (i, j) != (0, 0)],
            False,
            True,
        ),
    ],
)
def test_known_configurations(squares, disconnected, hole):
    d, h = coverage_gaps(one(*squares), aperture_deg=AP)
    assert (bool(d[0]), bool(h[0])) == (disconnected, hole)


@settings(max_examples=200)
@given(
    st.lists(st.tuples(st.floats(0, 30), st.floats(0, 30), st.floats(1, 8)), min_size=1, max_size=9)
)
def test_agrees_with_shapely_on_random_squares(squares):
    """Generic squares (no coinciding edges): disconnected <=> the union has several parts,
    hole <=> some part has an interior ring."""
    p = one(*squares)
    union = shapely.union_all(footprint_polygons(p[0], aperture_deg=AP))
    parts = shapely.get_parts(union)
    d, h = coverage_gaps(p, aperture_deg=AP)
    assert bool(d[0]) == (len(parts) > 1)
    assert bool(h[0]) == any(len(q.interiors) > 0 for q in parts)


def test_samples_are_independent():
    """The 3D labelling must not join consecutive samples."""
    p = np.concatenate([one((0, 0, 1), (1.5, 0, 1)), one((0, 0, 1), (9, 0, 1))] * 3000)
    d, h = coverage_gaps(p, aperture_deg=AP)  # crosses the 2048-sample blocks
    assert d.tolist() == [False, True] * 3000 and not h.any()


def test_circularity_of_one_square_and_of_a_grid():
    # the leader at the centre of its square: min = d, max = d sqrt(2)
    assert circularity(one((0, 0, 3)), aperture_deg=AP)[0] == pytest.approx(1 / np.sqrt(2))
    grid = [(2 * j, 2 * i, 1.2) for i in (0, -1, 1) for j in (0, -1, 1)]
    assert circularity(one(*grid), aperture_deg=AP)[0] == pytest.approx(1 / np.sqrt(2))
    # The union of that grid is the square [-3.2, 3.2]^2. Leader moved to (0.3, 0): nearest
    # edge 3.2 - 0.3 = 2.9 m, farthest corner (-3.2, +-3.2) at hypot(3.5, 3.2) m.
    off = [(0.3, 0, 1.2)] + grid[1:]
    cp = circularity(one(*off), aperture_deg=AP)[0]
    assert cp == pytest.approx(2.9 / np.hypot(3.5, 3.2), abs=1e-9)
    # At (0.5, 0) its square [-0.7, 1.7] no longer reaches the followers' inner edge at x = -0.8:
    # a 0.1 m wide hole opens 1.2 m from the leader, and that hole is the nearest boundary.
    off = [(0.5, 0, 1.2)] + grid[1:]
    cp = circularity(one(*off), aperture_deg=AP)[0]
    assert cp == pytest.approx(1.2 / np.hypot(3.7, 3.2), abs=1e-9)


@given(
    st.lists(
        st.tuples(st.floats(-20, 20), st.floats(-20, 20), st.floats(1, 8)), min_size=1, max_size=9
    )
)
def test_circularity_lies_in_0_1(squares):
    cp = circularity(one(*squares), aperture_deg=AP)[0]
    assert 0 < cp <= 1
