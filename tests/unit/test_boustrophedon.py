"""The boustrophedon lanes of the ch. 5 baseline (`planners.boustrophedon`): their heights,
their ends, their alternation, and the coverage their footprints give."""

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.planners.boustrophedon import boustrophedon_lanes, boustrophedon_path, lane_heights

RECT = shapely.Polygon([(0, 0), (100, 0), (100, 60), (0, 60)])
TRIANGLE = shapely.Polygon([(0, 0), (60, 0), (20, 50)])  # edges steeper than 45 degrees
PENTAGON = shapely.Polygon([(0, 0), (80, 0), (95, 40), (40, 70), (-10, 40)])  # two shallow
POLYGONS = {"rectangle": RECT, "triangle": TRIANGLE, "pentagon": PENTAGON}


def swept(path: np.ndarray, ex: float, ey: float) -> shapely.Geometry:
    """The region the footprint [-ex, ex] x [-ey, ey] sweeps along the polyline `path`: the
    union of the convex hulls of its copies at the ends of each segment (exact)."""
    corners = np.array([[-ex, -ey], [ex, -ey], [ex, ey], [-ex, ey]])
    if len(path) == 1:
        return shapely.Polygon(path[0] + corners)
    return shapely.union_all(
        [shapely.MultiPoint(np.vstack([a + corners, b + corners])).convex_hull
         for a, b in zip(path[:-1], path[1:], strict=True)]
    )  # fmt: skip


def test_lanes_start_an_inset_below_the_top_and_step_down_by_the_swath():
    ys = lane_heights(0.0, 60.0, swath_m=16.0, inset_m=10.0)
    assert ys[0] == 50.0
    np.testing.assert_allclose(np.diff(ys)[:-1], -16.0)
    assert 0 < ys[-2] - ys[-1] <= 16.0  # the last step shorter: raised to ymin + inset
    assert ys[-1] == 10.0
    np.testing.assert_allclose(lane_heights(0.0, 52.0, swath_m=14.0, inset_m=5.0), [47, 33, 19, 5])
    # A polygon no taller than two insets: the one lane (at most inset above the bottom).
    assert lane_heights(0.0, 8.0, swath_m=4.0, inset_m=5.0).tolist() == [3.0]
    with pytest.raises(ValueError, match="positive"):
        lane_heights(0.0, 8.0, swath_m=0.0, inset_m=5.0)


@pytest.mark.parametrize("name", sorted(POLYGONS))
def test_lanes_alternate_and_are_joined_end_to_end(name):
    lanes = boustrophedon_lanes(POLYGONS[name], swath_m=9.0, inset_m=5.0)
    dx = lanes[:, 1, 0] - lanes[:, 0, 0]
    assert np.all(dx[0::2] >= 0) and np.all(dx[1::2] <= 0)  # left to right, right to left
    assert np.all(lanes[:, 0, 1] == lanes[:, 1, 1])  # horizontal
    path = boustrophedon_path(POLYGONS[name], swath_m=9.0, inset_m=5.0)
    assert len(path) == 2 * len(lanes)  # no degenerate lane here
    np.testing.assert_array_equal(path, lanes.reshape(-1, 2))
    ymin, ymax = POLYGONS[name].bounds[1::2]
    assert lanes[0, 0, 1] == ymax - 5.0 and lanes[-1, 0, 1] - ymin <= 5.0


@pytest.mark.parametrize("name", sorted(POLYGONS))
def test_the_footprint_at_a_lane_end_just_reaches_the_polygon_in_its_band(name):
    polygon, inset, end = POLYGONS[name], 6.0, 4.0
    for lane in boustrophedon_lanes(polygon, swath_m=10.0, inset_m=inset, end_inset_m=end):
        y = lane[0, 1]
        band = polygon.intersection(shapely.box(-1e3, y - inset, 1e3, y + inset))
        x0, x1 = sorted(lane[:, 0])
        assert x0 - end == pytest.approx(band.bounds[0]) and x1 + end == pytest.approx(
            band.bounds[2]
        )


@pytest.mark.parametrize("name", ["rectangle", "triangle"])
def test_lanes_lie_inside_a_polygon_whose_edges_are_steeper_than_the_footprint(name):
    polygon = POLYGONS[name]
    path = boustrophedon_path(polygon, swath_m=8.0, inset_m=5.0)
    assert shapely.intersects_xy(polygon, path[:, 0], path[:, 1]).all()
    # ... at least the footprint's half extents inside for the rectangle.
    if name == "rectangle":
        assert shapely.intersects_xy(shapely.box(5, 5, 95, 55), path[:, 0], path[:, 1]).all()


def test_at_a_shallow_edge_the_lane_ends_overhang_by_at_most_the_documented_bound():
    """At an edge with |dx/dy| = m the lane end lies at most inset m - end_inset outside."""
    inset, end = 5.0, 5.0
    m = max(55 / 30, 50 / 30)  # the pentagon's two upper edges
    path = boustrophedon_path(PENTAGON, swath_m=8.0, inset_m=inset, end_inset_m=end)
    out = shapely.distance(PENTAGON, shapely.points(path))
    assert out.max() > 0  # the corners of the bands do need the overhang ...
    assert out.max() <= inset * m - end  # ... and no more than that


# (swath, inset, end) m: square footprints, abutting and overlapping bands; formation-like
# rectangles taller than wide.
FOOTPRINTS = [(10.0, 5.0, 5.0), (7.0, 5.0, 5.0), (30.0, 15.0, 6.0), (20.0, 12.0, 3.0)]


@pytest.mark.parametrize("name", sorted(POLYGONS))
@pytest.mark.parametrize(("swath", "inset", "end"), FOOTPRINTS)
def test_the_footprints_along_the_path_cover_the_polygon(name, swath, inset, end):
    polygon = POLYGONS[name]
    path = boustrophedon_path(polygon, swath_m=swath, inset_m=inset, end_inset_m=end)
    assert polygon.difference(swept(path, end, inset)).area == pytest.approx(0.0, abs=1e-9)


def test_a_band_narrower_than_the_footprint_gets_a_point_lane_at_its_middle():
    sliver = shapely.Polygon([(0, 0), (6, 0), (6, 40), (0, 40)])
    lanes = boustrophedon_lanes(sliver, swath_m=10.0, inset_m=5.0)  # 10 m footprint
    np.testing.assert_array_equal(lanes[:, :, 0], 3.0)
    path = boustrophedon_path(sliver, swath_m=10.0, inset_m=5.0)
    assert path[:, 0].tolist() == [3.0] * len(lanes)  # repeated points dropped
    assert sliver.difference(swept(path, 5.0, 5.0)).area == pytest.approx(0.0, abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    points=st.lists(
        st.tuples(st.floats(-50, 50), st.floats(-50, 50)), min_size=3, max_size=8, unique=True
    ),
    inset=st.floats(2.0, 15.0),
    ratio=st.floats(0.3, 1.0),
    end_ratio=st.floats(0.2, 1.0),
)
def test_any_convex_polygon_is_covered_when_the_swath_is_at_most_two_insets(
    points, inset, ratio, end_ratio
):
    polygon = shapely.MultiPoint(points).convex_hull
    if polygon.geom_type != "Polygon" or polygon.area < 1.0:
        return
    end = end_ratio * inset
    path = boustrophedon_path(polygon, swath_m=2 * inset * ratio, inset_m=inset, end_inset_m=end)
    assert polygon.difference(swept(path, end, inset)).area <= 1e-6 * polygon.area
