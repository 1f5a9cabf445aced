"""The online coverage planner of ch. 5 (Algorithm 1, the turn of Sec. 5.3 and Eq. (5.6)),
driven with hand-placed union shapes on an otherwise empty raster."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.metrics.coverage_grid import CoverageGrid
from mascot.planners.online_coverage import (
    BACK_M,
    ConvexArea,
    OnlineCoveragePlanner,
    PlannerSettings,
)

RECT = shapely.Polygon([(0, 0), (100, 0), (100, 60), (0, 60)])
TRIANGLE = shapely.Polygon([(0, 0), (120, 0), (60, 90)])
HALF = np.array([5.0, 5.0])  # two agents' footprints, 10 m squares


def planner(area=RECT, **kw) -> OnlineCoveragePlanner:
    """The planner as printed unless `stay_inside=True` is passed."""
    kw.setdefault("stay_inside", False)
    a = ConvexArea(area)
    return OnlineCoveragePlanner(a, PlannerSettings(**kw), CoverageGrid(a.polygon, margin_m=20))


def test_a_non_convex_area_or_one_without_a_horizontal_lowest_edge_is_refused():
    with pytest.raises(ValueError, match="not convex"):
        ConvexArea(shapely.Polygon([(0, 0), (10, 0), (10, 10), (5, 5), (0, 10)]))
    with pytest.raises(ValueError, match="lowest edge is not horizontal"):
        ConvexArea(shapely.Polygon([(0, 5), (5, 0), (10, 5), (5, 10)]))


def test_the_boundary_crossing_of_a_triangle():
    (x_l, s_l), (x_r, s_r) = ConvexArea(TRIANGLE).crossing(45.0)
    assert (x_l, x_r) == pytest.approx((30.0, 90.0))
    assert (s_l, s_r) == pytest.approx((1.5, -1.5))
    (x_l, s_l), (x_r, s_r) = ConvexArea(RECT).crossing(-7.0)  # clipped into the area
    assert (x_l, x_r) == (0.0, 100.0) and math.isinf(s_l) and math.isinf(s_r)


def test_the_border_regions_lie_outside_the_area_on_their_side():
    a = ConvexArea(TRIANGLE)
    bounds = (-20, -20, 140, 110)
    above, right = a.beyond("above", bounds), a.beyond("right", bounds)
    assert above.contains(shapely.Point(60, 100)) and above.contains(shapely.Point(10, 80))
    assert not above.intersects(shapely.Point(60, 45))
    assert right.contains(shapely.Point(110, 30)) and not right.contains(shapely.Point(10, 30))
    assert above.intersection(a.polygon).area == pytest.approx(0.0, abs=1e-9)


def test_in_a_lane_dx_is_dx_max_along_the_direction_of_flip():
    p = planner()
    centres = np.array([[30.0, 30.0], [40.0, 30.0]])
    assert p.plan(0, centres, HALF).d[0] == pytest.approx(0.1)
    p.flip = 1
    assert p.plan(1, centres, HALF).d[0] == pytest.approx(-0.1)


@settings(max_examples=25, deadline=None)
@given(top=st.floats(40.0, 75.0))
def test_dy_keeps_the_overlap_with_the_upper_border_within_the_band(top):
    """Algorithm 1, lines 3-8, in the first lane: p is the share of the (projected) union shape
    beyond the upper border; below L_thr the swarm moves up, from H_thr on it moves down, and
    in between it goes straight."""
    p = planner()
    centres = np.array([[30.0, top - 5.0], [40.0, top - 5.0]])  # the union shape's top at `top`
    step = p.plan(0, centres, HALF)
    share = 100 * max(0.0, min(top - 60.0, 10.0)) / 10.0  # of the 10 m high shape above y = 60
    assert step.p == pytest.approx(share, abs=2.5)  # a cell row of 0.25 m is 2.5 % of 10 m
    if step.p < 20.0:
        assert step.d[1] == pytest.approx(0.1 * (1 - step.p / 20.0))
    elif step.p >= 60.0:
        assert step.d[1] == pytest.approx(-0.1 * step.p / 100.0)
    else:
        assert step.d[1] == 0.0


def test_full_overlap_moves_down_by_dy_max():
    """ "Only when complete overlap occurs, i.e. p = 100, it results in d_y = -dy_max"."""
    p = planner()
    step = p.plan(0, np.array([[30.0, 75.0], [40.0, 75.0]]), HALF)
    assert step.p == pytest.approx(100.0) and step.d[1] == pytest.approx(-0.1)


def test_the_overlap_counts_the_previous_lanes_not_the_current_one():
    """The overall polygon is what was covered before the current lane's turn began."""
    p = planner()
    here = np.array([[30.0, 30.0], [40.0, 30.0]])
    p.observe(0, here, HALF)  # covered in this lane, right under the swarm
    assert p.plan(1, here, HALF).p == pytest.approx(0.0)


def test_a_turn_at_a_vertical_border_lasts_ceil_gamma_v_steps_down_then_flips():
    """Eq. (5.6) with a vertical border (turn_end = "steps", the thesis as printed)."""
    p = planner(turn_end="steps", gamma=2.0)
    centres = np.array([[90.0, 30.0], [95.0, 30.0]])  # the union shape touches x = 100
    first = p.plan(0, centres, HALF)
    assert first.turning and first.d[1] == pytest.approx(-0.1)
    v = 10.0  # the union shape's height, m
    steps = 1
    while p.flip == 0:
        assert p.plan(steps, centres, HALF).d[1] == pytest.approx(-0.1)
        steps += 1
    assert steps == math.ceil(2.0 * v) and p.turns == 1 and p.direction == -1


def test_a_turn_at_a_sloped_border_takes_rho_over_sigma_more_steps():
    """Eq. (5.6): ceil(gamma V + rho / |sigma|), sigma the slope of the border segment."""
    p = planner(TRIANGLE, turn_end="steps", gamma=2.0, rho=6.0, safedist=6.0)
    y = 30.0  # the union shape's lowest edge; the right border there is at x = 100
    centres = np.array([[85.0, y + 5], [90.0, y + 5]])  # its right edge at 95: safedist 5 m
    p.plan(0, centres, HALF)
    assert p._turn_left + 1 == math.ceil(2.0 * 10.0 + 6.0 / 1.5)


def test_the_turn_follows_a_sloped_border():
    p = planner(TRIANGLE, safedist=6.0)
    step = p.plan(0, np.array([[85.0, 35.0], [90.0, 35.0]]), HALF)
    # Down the right edge of slope -1.5: 0.1 m down is 0.1 / 1.5 m to the left, plus a push
    # toward the border (nothing of the shape is beyond it yet): within dx_max.
    assert step.turning and step.d[1] == pytest.approx(-0.1)
    assert -0.1 <= step.d[0] <= 0.1


def test_the_mission_is_done_when_the_lowest_edge_is_covered():
    p = planner()
    assert not p.done
    xs = np.arange(2.0, 100.0, 4.0)
    p.observe(0, np.column_stack([xs, np.full_like(xs, 1.0)]), np.full(len(xs), 2.5))
    assert p.done


def test_the_mission_is_done_once_the_swarm_has_passed_below_the_area():
    """ "The path planning algorithm keeps running until the swarm reaches the bottom of the
    area": a union shape wholly below the lowest edge ends it, covered edge or not."""
    p = planner()
    p.observe(0, np.array([[50.0, -6.0], [60.0, -6.0]]), HALF)  # top edge at y = -1
    assert p.done
    p.observe(1, np.array([[50.0, -4.0], [60.0, -4.0]]), HALF)  # its top at y = 1: inside
    assert not p.done


def test_outside_metrics_measure_the_flight_beyond_the_area():
    """The leader outside the area, the footprint area outside it and the depth below it, on
    hand-made flights over the 10 m square (its boundary counts as inside)."""
    from types import SimpleNamespace

    from mascot.systems.online_planner.metrics import outside_area

    square = shapely.box(0.0, 0.0, 10.0, 10.0)

    def flight(xy, half):
        xy = np.asarray(xy, dtype=float)
        return SimpleNamespace(area_polygon=square, area_bounds=square.bounds, positions=xy,
                               half_sides=np.full(xy.shape[:2], half))  # fmt: skip

    inside = flight([[[5.0, 5.0]], [[5.0, 1.0]], [[0.0, 5.0]]], 1.0)  # one on the boundary
    assert outside_area(inside) == {
        "leader_outside_area_fraction": 0.0,
        "footprint_outside_area_fraction": pytest.approx(1 / 6),  # half of one of 3 squares
        "leader_below_area_m": 0.0,
    }
    below = flight([[[5.0, 5.0], [5.0, 7.0]], [[5.0, -2.5], [5.0, 7.0]]], 1.0)
    out = outside_area(below)
    assert out["leader_outside_area_fraction"] == 0.5
    assert out["footprint_outside_area_fraction"] == pytest.approx(0.25)  # 1 of 4 squares
    assert out["leader_below_area_m"] == 2.5


# -- staying inside (beyond the thesis, `stay_inside`): an ideal swarm flies the planner's steps


def fly(p: OnlineCoveragePlanner, start, offsets, half, max_steps=20_000):
    """The planner in a loop with a rigid formation that moves by d each step: the leader at
    `start`, the others at `offsets` from it. (steps flown, (K, 2) leader, (K,) union y_low)."""
    leader = np.asarray(start, dtype=float)
    offsets = np.vstack([[0.0, 0.0], offsets])
    half = np.full(len(offsets), half)
    path, lows = [], []
    for k in range(max_steps):
        centres = leader + offsets
        p.observe(k, centres, half)
        path.append(leader.copy())
        lows.append(float(np.min(centres[:, 1] - half)))
        if p.done:
            return k, np.array(path), np.array(lows)
        leader = leader + p.plan(k, centres, half).d
    raise AssertionError(f"not done after {max_steps} steps")


@st.composite
def convex_areas(draw):
    """A convex polygon with its lowest edge horizontal: a base 60-140 m wide on y = 0, a top
    point 40-100 m high and 1-4 more points above the base, as their convex hull."""
    w = draw(st.floats(60.0, 140.0))
    h = draw(st.floats(40.0, 100.0))
    n = draw(st.integers(1, 4))
    pts = [(draw(st.floats(-0.3 * w, 1.3 * w)), draw(st.floats(0.3 * h, h))) for _ in range(n)]
    top = (draw(st.floats(0.0, w)), h)
    hull = shapely.MultiPoint([(0.0, 0.0), (w, 0.0), top, *pts]).convex_hull
    ConvexArea(hull)  # the lowest edge is the base
    return hull


FORMATION = np.array([[-6.0, -6.0], [6.0, -6.0]])  # two followers below the leader, abreast


def start_of(area: shapely.Polygon, half: float) -> np.ndarray:
    """The leader at the area's top-left, far enough inside for the formation's footprints."""
    inner = area.buffer(-(half + 6.0))
    if inner.is_empty:
        return None
    v = np.asarray(inner.exterior.coords)[:-1]
    top = v[v[:, 1] >= v[:, 1].max() - 1e-6]
    return top[np.argmin(top[:, 0])]


@settings(max_examples=12, deadline=None)
@given(area=convex_areas(), turn_end=st.sampled_from(["steps", "overlap"]))
def test_staying_inside_no_turn_goes_below_the_lowest_edge_and_the_leader_stays_in(area, turn_end):
    """Zero tolerance: with an ideal swarm the union shape never descends below the area's
    lowest edge and the leader never leaves the area; and the sweep ends (`fly` fails if not).
    Coverage itself is measured on the flown missions (`ch5_turn_rule_sweep`)."""
    start = start_of(area, 5.0)
    if start is None:
        return
    a = ConvexArea(area)
    grid = CoverageGrid(a.polygon, cell_m=0.5, margin_m=25)
    s = PlannerSettings(dx_max=0.5, dy_max=0.5, turn_end=turn_end, gamma=3.0, stay_inside=True)
    p = OnlineCoveragePlanner(a, s, grid)
    _, path, lows = fly(p, start, FORMATION, 5.0)
    assert lows.min() >= 0.0  # the lowest edge is y = 0
    assert shapely.intersects_xy(area, path[:, 0], path[:, 1]).all()


def test_as_printed_the_swarm_goes_below_a_triangle_and_with_stay_inside_it_does_not():
    """The finding that made the floor: the printed turn at the sloped border of a triangle
    runs below the lowest edge."""
    start = start_of(TRIANGLE, 5.0)
    lows = {}
    for stay in (False, True):
        a = ConvexArea(TRIANGLE)
        s = PlannerSettings(dx_max=0.5, dy_max=0.5, gamma=3.0, stay_inside=stay)
        p = OnlineCoveragePlanner(a, s, CoverageGrid(a.polygon, cell_m=0.5, margin_m=40))
        lows[stay] = fly(p, start, FORMATION, 5.0)[2].min()
    assert lows[False] < -1.0 and lows[True] >= 0.0


def test_a_hole_just_above_the_lowest_edge_does_not_end_the_mission():
    """The end rule with a planted hole: everything covered but a 4 m strip just above the
    lowest edge (the edge's own cells covered). As printed the mission is done at once; with
    stay_inside the lowest lane is flown and covers the hole."""
    for stay in (False, True):
        p = planner(stay_inside=stay, dx_max=0.5, dy_max=0.5, gamma=3.0)
        xs, ys = p.grid.cell_centres()
        X, Y = np.meshgrid(xs, ys)
        hole = p.grid.inside & (Y > 1.0) & (Y < 5.0) & (X > 40.0) & (X < 60.0)
        planted = p.grid.inside & ~hole
        p.observe(0, np.column_stack([X[planted], Y[planted]]), np.zeros(planted.sum()))
        if not stay:
            assert p.done
            continue
        assert not p.done
        fly(p, [50.0, 40.0], FORMATION, 5.0)
        assert (p.grid.first_step[hole] >= 0).all() and p.done


def test_safedist_reaches_a_side_vertex_within_the_union_shapes_band():
    """A hexagon's right vertex at (100, 30): a union shape over y in [25, 35] with its right
    edge at x = 97 is past the border on its lowest edge's line (x = 96.7 there: the printed
    rule turns, leaving the wedge up to the vertex) but 3 m short of the vertex."""
    hexagon = shapely.Polygon([(20, 0), (80, 0), (100, 30), (80, 60), (20, 60), (0, 30)])
    centres = np.array([[87.0, 30.0], [92.0, 30.0]])
    printed = planner(hexagon).plan(0, centres, HALF)
    inside = planner(hexagon, stay_inside=True).plan(0, centres, HALF)
    assert printed.turning and not inside.turning


def test_cleanup_flies_to_every_hole_left():
    """With `cleanup` the mission ends only when every cell of the area is covered: holes
    planted anywhere (here three 3 m squares) are flown to after the sweep."""
    p = planner(stay_inside=True, cleanup=True, dx_max=0.5, dy_max=0.5)
    xs, ys = p.grid.cell_centres()
    X, Y = np.meshgrid(xs, ys)
    holes = np.zeros_like(p.grid.inside)
    for cx, cy in ((20.0, 45.0), (70.0, 30.0), (95.0, 10.0)):
        holes |= (np.abs(X - cx) < 1.5) & (np.abs(Y - cy) < 1.5)
    planted = p.grid.inside & ~holes
    p.observe(0, np.column_stack([X[planted], Y[planted]]), np.zeros(planted.sum()))
    p._swept = True  # the sweep is over; only the clean-up is left
    assert not p.done
    fly(p, [50.0, 40.0], np.zeros((0, 2)), 2.0)
    assert p.grid.coverage_fraction == 1.0


def test_on_an_upper_border_sloping_down_to_a_side_vertex_the_leader_slides_down_it():
    """A pentagon's upper-right edge runs from its top (40, 70) down to its right vertex
    (95, 40). A leader on that edge (1 m inside) cannot advance along x at its height, but the
    area widens below it: turning there left a 180 m^2 wedge below the vertex uncovered
    (96.6 % coverage, N = 6). It slides down along the edge instead, and turns only when
    safedist says so."""
    pentagon = shapely.Polygon([(0, 0), (80, 0), (95, 40), (40, 70), (-10, 40)])
    edge_x = 95 - 55 * (63 - 40) / 30  # the edge at y = 63
    x = edge_x - 1.0 / math.sin(math.atan(30 / 55)) - 0.05  # just inside the 1 m margin
    centres = np.array([[x, 63.0], [x - 6, 57.0]])
    step = planner(pentagon, stay_inside=True).plan(0, centres, HALF)
    assert not step.turning
    assert step.d[0] > 0 and step.d[1] < 0  # down and on
    assert ConvexArea(pentagon.buffer(-1.0, join_style="mitre")).contains(*(centres[0] + step.d))


@pytest.mark.parametrize("open_m", [10.0, 0.5])
def test_a_lowest_lane_that_leaves_the_floor_open_behind_it_flies_back_once(open_m):
    """A lowest lane reaching the right side with the lowest edge's first `open_m` metres (its
    bottom row of cells) still open behind it: with 10 m open (more than `BACK_M`) it turns
    into one lane back along the floor, and at the other side the sweep ends even if the
    edge is still open (a corner the footprints cannot reach must not keep it going); with
    0.5 m open the sweep ends at once (the rectangle N = 8, seed 4, left 202 m^2 in its lower
    left corner this way before)."""
    p = planner(stay_inside=True)
    xs, ys = p.grid.cell_centres()
    X, Y = np.meshgrid(xs, ys)
    hole = p.grid.inside & (X < open_m) & (Y < p.grid.cell_m)
    planted = p.grid.inside & ~hole
    p.observe(0, np.column_stack([X[planted], Y[planted]]), np.zeros(planted.sum()))
    right = np.array([[95.5, 5.0], [90.5, 5.0]])  # the union shape on the floor, at the side
    step = p.plan(1, right, HALF)
    if open_m < BACK_M:
        assert p.swept and not step.turning
        return
    assert step.turning and not p.swept
    while p.plan(2, right, HALF).turning:  # the turn on the floor ends at once: a flip
        pass
    assert p.direction == -1
    left = np.array([[4.5, 5.0], [9.5, 5.0]])  # flown back, the strip still open
    p.plan(3, left, HALF)
    assert p.swept
