"""Reference rules (7.3)-(7.26) of the grid formation, Sec. 7.2."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.metrics.formation import coverage_gaps
from mascot.planners.grid_formation import (
    GridLayout,
    formation_offsets,
    grid_reference,
    required_neighbours,
)

SQUARE = [(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)]
GEOM_TOL_M = 1e-9  # the rules are exact arithmetic on positions: round-off only


def grid_references(layout, xy, d, leader_ref, *, gamma, corner_rule="blend"):
    """Every agent's `grid_reference` from the positions (N, 2) and half sides (N,)."""
    d = np.broadcast_to(np.asarray(d, dtype=float), (layout.n_agents,))

    def state(j):
        return None if j < 0 else (xy[j, 0], xy[j, 1], d[j])

    return np.array(
        [
            grid_reference(
                layout,
                a,
                d[a],
                state(layout.h[a]),
                state(layout.v[a]),
                leader_ref,
                gamma=gamma,
                corner_rule=corner_rule,
            )
            for a in range(layout.n_agents)
        ]
    )


def grown_grid(extra) -> list[tuple[int, int]]:
    cells = {(0, 0)}
    for c in sorted(extra, key=lambda c: abs(c[0]) + abs(c[1])):
        if all(n in cells for n in required_neighbours(c)[1]):
            cells.add(c)
    return sorted(cells, key=lambda c: (abs(c[0]) + abs(c[1]), c))


grids = st.sets(st.tuples(st.integers(-3, 3), st.integers(-3, 3)), max_size=24).map(grown_grid)


def settle(layout, d, gamma, rule="blend"):
    """Positions where every agent sits at its reference (leader at the origin): iterate the
    rules; each agent depends only on agents closer to the leader, so this is exact after
    max(|row| + |col|) + 1 sweeps."""
    xy = np.zeros((layout.n_agents, 2))
    for _ in range(int(np.abs(layout.cells).sum(axis=1).max()) + 2):
        xy = grid_references(layout, xy, d, np.zeros(2), gamma=gamma, corner_rule=rule)
    return xy


@settings(deadline=None)  # the first example loads the compiled rule (numba's cache)
@given(grids, st.floats(1.0, 20.0), st.floats(0.0, 0.99))
def test_the_equal_size_grid_is_a_fixed_point(cells, d, overlap):
    # gamma < 2 d, as the schema requires (grid.gamma_m below a footprint's side): with
    # gamma >= 2 d neighbours would sit on or past each other.
    gamma = overlap * 2 * d
    layout = GridLayout.from_cells(cells)
    xy = formation_offsets(layout, half_side=d, gamma=gamma)
    ref = grid_references(layout, xy, np.full(layout.n_agents, d), np.zeros(2), gamma=gamma)
    np.testing.assert_allclose(ref, xy, atol=GEOM_TOL_M * d)


def test_axis_rules_as_printed():
    layout = GridLayout.from_cells([(0, 0), (0, 1), (0, -1), (1, 0), (-1, 0)])
    xy = np.array([[1.0, 2.0], [20.0, 5.0], [-15.0, -1.0], [3.0, 18.0], [-2.0, -20.0]])
    d = np.array([6.0, 7.0, 8.0, 9.0, 10.0])
    lead, g = np.array([1.5, 2.5]), 2.0
    ref = grid_references(layout, xy, d, lead, gamma=g)
    expected = [
        lead,
        [xy[0, 0] + d[0] + d[1] - g, lead[1]],  # (7.3), (7.4)
        [xy[0, 0] - d[0] - d[2] + g, lead[1]],  # (7.7), (7.8)
        [lead[0], xy[0, 1] + d[0] + d[3] - g],  # (7.5), (7.6)
        [lead[0], xy[0, 1] - d[0] - d[4] + g],  # (7.9), (7.10)
    ]
    np.testing.assert_allclose(ref, expected, atol=GEOM_TOL_M)


def quadrant(cell, h_xy, v_xy, d, rule="thesis", gamma=2.0):
    """Reference of `cell` whose neighbours towards the axes sit at h_xy (same row) and v_xy
    (same column); half sides d = (own, h, v)."""
    r, c = cell
    sr, sc = np.sign(r), np.sign(c)
    layout = GridLayout.from_cells([(0, 0), (r, 0), (0, c), (r, c)])
    xy = np.array([[0.0, 0.0], h_xy, v_xy, [0.0, 0.0]])
    assert tuple(layout.cells[1]) == (r, 0) and layout.h[3] == 1 and layout.v[3] == 2, (sr, sc)
    dd = np.array([5.0, d[1], d[2], d[0]])
    return grid_references(layout, xy, dd, np.zeros(2), gamma=gamma, corner_rule=rule)[3]


@pytest.mark.parametrize("overlap", [False, True])
def test_first_quadrant_as_printed(overlap):
    """(7.11)-(7.12) when the neighbours do not overlap, (7.13)-(7.14) when they do."""
    d, g = (6.0, 7.0, 8.0), 2.0
    h = np.array([0.0, 12.0])  # (1, 0), left of (1, 1)
    v = np.array([14.0, 0.0]) if overlap else np.array([20.0, -5.0])  # (0, 1), below
    f = max if overlap else min
    x = f(h[0] + d[1], v[0] - d[2]) + d[0] - g
    y = f(h[1] - d[1], v[1] + d[2]) + d[0] - g
    np.testing.assert_allclose(quadrant((1, 1), h, v, d, gamma=g), [x, y], atol=GEOM_TOL_M)


@pytest.mark.parametrize("overlap", [False, True])
def test_other_quadrants_follow_the_printed_rules_up_to_the_noted_typos(overlap):
    """(7.15)-(7.19), (7.21) as printed; (7.20), (7.22)-(7.26) with the corrections listed in
    grid_references (the bottom half's edges facing the neighbours, the agent's own d)."""
    d, g = (6.0, 7.0, 8.0), 2.0
    f, o = (min, max) if overlap else (max, min)  # f for the mirrored-min axis, o otherwise
    # (i, -q): h = (1, 0) at x = 0, v = (0, -1) below.
    h, v = np.array([0.0, 12.0]), (np.array([-14.0, 0.0]) if overlap else np.array([-20, -5.0]))
    x = f(h[0] - d[1], v[0] + d[2]) - d[0] + g  # (7.15) / (7.17)
    y = o(h[1] - d[1], v[1] + d[2]) + d[0] - g  # (7.16) / (7.18)
    np.testing.assert_allclose(quadrant((1, -1), h, v, d, gamma=g), [x, y], atol=GEOM_TOL_M)
    # (-p, -q): h = (-1, 0), v = (0, -1).
    h, v = np.array([0.0, -12.0]), (np.array([-14.0, 0.0]) if overlap else np.array([-20, 5.0]))
    x = f(h[0] - d[1], v[0] + d[2]) - d[0] + g  # (7.19) / (7.21)
    y = f(h[1] + d[1], v[1] - d[2]) - d[0] + g  # (7.20) / (7.22), corrected edges and d
    np.testing.assert_allclose(quadrant((-1, -1), h, v, d, gamma=g), [x, y], atol=GEOM_TOL_M)
    # (-p, j): h = (-1, 0), v = (0, 1).
    h, v = np.array([0.0, -12.0]), (np.array([14.0, 0.0]) if overlap else np.array([20, 5.0]))
    x = o(h[0] + d[1], v[0] - d[2]) + d[0] - g  # (7.23) / (7.25), corrected
    y = f(h[1] + d[1], v[1] - d[2]) - d[0] + g  # (7.24) / (7.26), corrected edges
    np.testing.assert_allclose(quadrant((-1, 1), h, v, d, gamma=g), [x, y], atol=GEOM_TOL_M)


@settings(max_examples=60, deadline=None)
@given(
    grids,
    st.lists(st.floats(6.0, 15.0), min_size=49, max_size=49),
    st.floats(0.5, 4.0),
    st.sampled_from(["blend", "thesis"]),
)
def test_agents_at_their_references_leave_no_gap(cells, sizes, gamma, rule):
    """ "This formulation of the reference points avoids the formation of blind spots" (Sec.
    7.2): with any footprint sizes, the settled grid is connected and has no hole."""
    layout = GridLayout.from_cells(cells)
    d = np.array(sizes[: layout.n_agents])
    xy = settle(layout, d, gamma, rule)
    pos = np.column_stack([xy, d])[None]  # aperture 90 deg: half side = z
    disconnected, holes = coverage_gaps(pos, aperture_deg=90.0)
    assert not disconnected[0] and not holes[0]


@settings(deadline=None)
@given(grids, st.lists(st.floats(6.0, 15.0), min_size=49, max_size=49), st.floats(0.0, 4.0))
def test_mirroring_the_swarm_mirrors_the_references(cells, sizes, gamma):
    layout = GridLayout.from_cells(cells)
    mirrored = GridLayout.from_cells([(r, -c) for r, c in layout.cells])
    d = np.array(sizes[: layout.n_agents])
    rng = np.random.default_rng(len(cells))
    xy = formation_offsets(layout, half_side=10.0, gamma=gamma) + rng.normal(0, 2, (len(d), 2))
    ref = grid_references(layout, xy, d, np.array([0.3, -0.2]), gamma=gamma)
    flip = np.array([-1.0, 1.0])
    # mirrored.cells lists the same agents in the same order (leader first, then as given).
    ref_m = grid_references(mirrored, xy * flip, d, np.array([-0.3, -0.2]), gamma=gamma)
    np.testing.assert_allclose(ref_m, ref * flip, atol=1e-9)
