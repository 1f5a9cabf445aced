"""Raster coverage bookkeeping of the ch. 5 online planner (`mascot.metrics.coverage_grid`)."""

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mascot.metrics.coverage_grid import CoverageGrid

RECTANGLE = shapely.box(0.0, 0.0, 100.0, 80.0)
PENTAGON = shapely.Polygon([[0, 0], [80, 0], [95, 40], [40, 70], [-10, 40]])


def _boxes(centres, half):
    c, r = np.asarray(centres, dtype=float), np.asarray(half, dtype=float)
    return shapely.box(c[:, 0] - r, c[:, 1] - r, c[:, 0] + r, c[:, 1] + r)


def _squares(area: shapely.Polygon):
    """1-12 squares of half side 2-15 m with centres over the area's box grown by 10 m."""
    minx, miny, maxx, maxy = area.bounds
    square = st.tuples(
        st.floats(minx - 10, maxx + 10), st.floats(miny - 10, maxy + 10), st.floats(2.0, 15.0)
    )
    return st.lists(square, min_size=1, max_size=12)


# -- exactness against shapely ----------------------------------------------------------------


@pytest.mark.parametrize("area", [RECTANGLE, PENTAGON], ids=["rectangle", "pentagon"])
@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_covered_area_matches_shapely(area, data):
    """The raster's covered area is the exact area of union(boxes) & area up to its sampling
    error (centre sampling misclassifies at most the cells the boundary crosses, about
    cell_m / 2 per metre of boundary, and the errors of the edges partly cancel). The issue
    demands 0.5 % of the area's area at cell_m = 0.25."""
    squares = np.array(data.draw(_squares(area)))
    centres, half = squares[:, :2], squares[:, 2]
    grid = CoverageGrid(area, cell_m=0.25)
    # Added over a few steps, as a mission would; the returned counts add up.
    new = sum(grid.add_squares(k, centres[k::3], half[k::3]) for k in range(3))
    exact = shapely.union_all(_boxes(centres, half)).intersection(area).area
    assert abs(grid.covered_area_m2 - exact) <= 0.005 * area.area
    assert new == grid.covered_cells == np.count_nonzero(grid.covered_mask())
    assert grid.coverage_fraction == grid.covered_cells / np.count_nonzero(grid.inside)


def test_grid_aligned_squares_are_exact():
    """Squares whose edges lie on cell boundaries hold whole cells: the count is exact."""
    grid = CoverageGrid(RECTANGLE, cell_m=0.25)
    centres = np.array([[10.5, 20.25], [14.0, 22.0], [99.0, 79.0], [-1.0, 40.0], [50.0, 40.0]])
    half = np.array([3.75, 2.5, 3.0, 2.0, 0.25])
    grid.add_squares(0, centres, half)
    exact = shapely.union_all(_boxes(centres, half)).intersection(RECTANGLE).area
    assert grid.covered_area_m2 == exact  # multiples of 1/16 m^2: exact in float64
    assert grid.covered_cells == exact / 0.0625


def test_inside_counts_the_area_boundary():
    """A cell centre on the area's boundary is inside (here on the triangle's hypotenuse)."""
    grid = CoverageGrid(shapely.Polygon([(0, 0), (4, 0), (0, 4)]), cell_m=1.0)
    assert grid.shape == (4, 4)
    # Centres (ix + 0.5, iy + 0.5) with ix + iy <= 3 are inside, ix + iy = 3 on the hypotenuse.
    iy, ix = np.indices(grid.shape)
    np.testing.assert_array_equal(grid.inside, ix + iy <= 3)
    assert not grid.mask_of(grid.area, boundary=False)[3, 0]


def test_squares_are_closed_on_cell_centres():
    """An edge that lies on a cell centre includes that cell, whatever the rounding of an
    origin and a cell that are not binary fractions; two squares sharing that edge both hold
    the cell, and it is counted once."""
    grid = CoverageGrid(shapely.box(0.1, 0.3, 30.1, 20.3), cell_m=0.1)
    xs, ys = grid.cell_centres()
    for lo, hi in [(0, 0), (3, 17), (41, 250), (7, 299)]:
        g = CoverageGrid(grid.area, cell_m=0.1)
        r = (xs[hi] - xs[lo]) / 2
        g.add_squares(0, [[xs[lo] + r, ys[100]]], [r])
        columns = np.flatnonzero(g.first_step[100] == 0)
        assert columns.min() == lo and columns.max() == hi
    # Two squares meeting on the column of centre xs[50]: 10 + 11 columns, 20 cells shared
    # by neither twice.
    g = CoverageGrid(grid.area, cell_m=0.1)
    a, b = (xs[50] - xs[40]) / 2, (xs[60] - xs[50]) / 2
    new = g.add_squares(0, [[xs[40] + a, ys[100]], [xs[50] + b, ys[100]]], [a, b])
    assert np.count_nonzero(g.first_step[100] == 0) == 21
    assert new == g.covered_cells == np.count_nonzero(g.first_step >= 0)


def test_parts_outside_the_raster_are_ignored():
    grid = CoverageGrid(RECTANGLE, cell_m=0.5, margin_m=5.0)
    assert (grid.x0, grid.y0) == (-5.0, -5.0) and grid.shape == (180, 220)
    new = grid.add_squares(0, [[0.0, 0.0], [500.0, 500.0]], [10.0, 10.0])
    assert new == 20 * 20  # the quarter [0, 10]^2 of the area
    assert np.count_nonzero(grid.first_step >= 0) == 30 * 30  # [-5, 10]^2 of the raster
    assert grid.fraction([[500.0, 500.0]], [10.0], covered_before=1) == 0.0


def test_steps_never_decrease_and_inputs_are_checked():
    grid = CoverageGrid(RECTANGLE)
    grid.add_squares(3, [[10.0, 10.0]], [2.0])
    grid.add_squares(3, [[20.0, 10.0]], [2.0])  # several calls at one step
    with pytest.raises(ValueError, match="never decrease"):
        grid.add_squares(2, [[10.0, 10.0]], [2.0])
    with pytest.raises(ValueError, match="non-negative"):
        grid.add_squares(4, [[10.0, 10.0]], [-1.0])
    with pytest.raises(ValueError, match="half sides"):
        grid.add_squares(4, [[10.0, 10.0], [0.0, 0.0]], [1.0])
    with pytest.raises(ValueError, match="finite"):
        grid.fraction([[np.nan, 10.0]], [1.0], covered_before=4)
    with pytest.raises(ValueError, match="covered_before"):
        grid.fraction([[10.0, 10.0]], [1.0])
    with pytest.raises(ValueError, match="shape"):
        grid.fraction([[10.0, 10.0]], [1.0], mask=np.zeros((3, 3), dtype=bool))


# -- fraction (the percentage of overlap p of Sec. 5.3) ------------------------------------------


def test_fraction_of_overlap():
    grid = CoverageGrid(RECTANGLE, cell_m=0.25)
    grid.add_squares(0, [[50.0, 40.0]], [10.0])
    assert grid.fraction([[52.0, 38.0]], [5.0], covered_before=1) == 1.0  # inside it
    assert grid.fraction([[80.0, 40.0]], [5.0], covered_before=1) == 0.0  # disjoint
    # Half of the square [50.2, 70.2] x [30, 50] lies in [40, 60]: 0.5 up to a column of its
    # 80 (here 39 columns of centres 50.375 ... 59.875).
    half = grid.fraction([[60.2, 40.0]], [10.0], covered_before=1)
    assert abs(half - 0.5) <= 1 / 80 + 1e-12
    # The union of two squares, one covered and one not, of equal size: one half.
    assert grid.fraction([[50.0, 40.0], [80.0, 40.0]], [5.0, 5.0], covered_before=1) == 0.5
    assert grid.fraction([[500.0, 500.0]], [5.0], covered_before=1) == 0.0  # no cell


def test_fraction_covered_before_excludes_later_steps():
    grid = CoverageGrid(RECTANGLE, cell_m=0.25)
    grid.add_squares(0, [[20.0, 40.0]], [5.0])
    grid.add_squares(5, [[40.0, 40.0]], [5.0])
    both = [[20.0, 40.0], [40.0, 40.0]]
    assert grid.fraction(both, [5.0, 5.0], covered_before=0) == 0.0
    assert grid.fraction(both, [5.0, 5.0], covered_before=1) == 0.5
    assert grid.fraction(both, [5.0, 5.0], covered_before=5) == 0.5
    assert grid.fraction(both, [5.0, 5.0], covered_before=6) == 1.0


def test_fraction_counts_the_mask():
    grid = CoverageGrid(RECTANGLE, cell_m=0.25, margin_m=10.0)
    ny, nx = grid.shape
    above = grid.mask_of(shapely.box(-10.0, 80.0, 110.0, 90.0), boundary=False)
    assert np.count_nonzero(above) == nx * 40 and not np.any(above & grid.inside)
    # A square straddling the upper border: half its cells lie above it.
    assert grid.fraction([[50.0, 80.0]], [5.0], mask=above) == 0.5
    # Mask or covered: the lower half is covered at step 0, so all of it counts.
    grid.add_squares(0, [[50.0, 77.5]], [2.5])  # [47.5, 52.5] x [75, 80]
    assert grid.fraction([[50.0, 80.0]], [5.0], mask=above, covered_before=1) == 0.75
    assert grid.fraction([[50.0, 80.0]], [5.0], mask=above, covered_before=0) == 0.5


# -- holes and the coverage series (Sec. 5.7) ----------------------------------------------------


def _tiling(half: float, skip=()):
    """Centres of a 5 x 4 tiling of the 100 x 80 rectangle by 20 m squares, less `skip`."""
    centres = [(10.0 + 20 * i, 10.0 + 20 * j) for i in range(5) for j in range(4)]
    centres = np.array([c for c in centres if c not in skip])
    return centres, np.full(len(centres), half)


def test_holes():
    grid = CoverageGrid(RECTANGLE, cell_m=0.25)
    centres, half = _tiling(10.1, skip={(50.0, 30.0)})
    grid.add_squares(0, centres, half)
    count, area = grid.holes()
    # The open square hole (40.1, 59.9) x (20.1, 39.9): 392.04 m^2, up to a cell along its
    # boundary (79.2 m of it).
    assert count == 1
    assert abs(area - 19.8**2) <= 4 * 19.8 * grid.cell_m
    assert area == RECTANGLE.area - grid.covered_area_m2
    # Full coverage: no hole.
    grid.add_squares(1, *_tiling(10.1))
    assert grid.holes() == (0, 0.0)
    assert grid.coverage_fraction == 1.0


def test_holes_are_4_connected():
    """Two uncovered cells touching at a corner only are two spots."""
    grid = CoverageGrid(shapely.box(0, 0, 3, 3), cell_m=1.0)
    grid.add_squares(0, [[1.5, 1.5]], [1.5])
    grid.first_step[0, 0] = grid.first_step[1, 1] = -1  # a diagonal pair left uncovered
    assert grid.holes() == (2, 2.0)


def _mission(n_steps: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.normal(0.0, 2.0, (n_steps, 2)), axis=0) + (50.0, 40.0)
    centres = walk[:, None, :] + rng.normal(0.0, 8.0, (1, 4, 2))
    return centres, rng.uniform(2.0, 10.0, (n_steps, 4))


def test_coverage_series_is_the_running_coverage():
    centres, half = _mission(120)
    grid = CoverageGrid(PENTAGON, cell_m=0.5)
    for k in range(len(centres)):
        grid.add_squares(k, centres[k], half[k])
    series = grid.coverage_series(len(centres))
    assert series.shape == (len(centres),)
    assert np.all(np.diff(series) >= 0)
    assert series[-1] == grid.coverage_fraction
    for k in (0, 17, 63):
        replay = CoverageGrid(PENTAGON, cell_m=0.5)
        for j in range(k + 1):
            replay.add_squares(j, centres[j], half[j])
        assert series[k] == replay.coverage_fraction
    assert grid.coverage_series(10)[-1] == series[9]


# -- flat cost in the mission length -------------------------------------------------------------

_TOUCHED: list[int] = []


class _Tracked(np.ndarray):
    """An array that logs the size of every array it hands to numpy (ufuncs, functions,
    indexing): what an operation on the grid's state reads or writes."""

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        out = kwargs.get("out", ())
        _TOUCHED.extend(a.size for a in (*inputs, *out) if isinstance(a, _Tracked))
        inputs = tuple(a.view(np.ndarray) if isinstance(a, _Tracked) else a for a in inputs)
        if out:
            kwargs["out"] = tuple(a.view(np.ndarray) if isinstance(a, _Tracked) else a for a in out)
        return getattr(ufunc, method)(*inputs, **kwargs)

    def __array_function__(self, func, types, args, kwargs):
        _TOUCHED.extend(a.size for a in (*args, *kwargs.values()) if isinstance(a, _Tracked))
        return super().__array_function__(func, types, args, kwargs)

    def __getitem__(self, key):
        out = super().__getitem__(key)
        _TOUCHED.append(np.size(out))
        return out

    def __setitem__(self, key, value):
        _TOUCHED.append(self.size)
        super().__setitem__(key, value)


def test_per_step_work_is_bounded_by_the_footprints_window():
    """Not a timing: the grid's state arrays log what each call touches. Over a long mission
    that sweeps the area back and forth (the covered region, and its boundary, growing), every
    access of `add_squares` and `fraction` stays within the squares' bounding window, the work
    per step is the same at the end as at the start, and the coverage percentage is read
    without touching the raster."""
    grid = CoverageGrid(RECTANGLE, cell_m=0.25, margin_m=15.0)
    grid.first_step = grid.first_step.view(_Tracked)
    grid.inside = grid.inside.view(_Tracked)
    offsets = np.array([[0.0, -12.0], [0.0, 0.0], [0.0, 12.0]])
    half = np.array([6.0, 8.0, 6.0])
    window = (2 * 8.0 / 0.25 + 1) * ((24.0 + 2 * 6.0) / 0.25 + 1)  # cells of the union's box
    per_step = []
    k = 0
    for sweep in range(12):  # 12 passes of 320 steps: 3,840 steps over the same lanes
        for i in range(320):
            x = 10.0 + 0.25 * (i if sweep % 2 == 0 else 319 - i)
            y = 20.0 + 40.0 * (sweep % 2)
            centres = np.array([x, y]) + offsets
            _TOUCHED.clear()
            grid.add_squares(k, centres, half)
            grid.fraction(centres + (0.25, 0.0), half, covered_before=k)
            grid.fraction(centres + (0.25, 0.0), half, mask=grid.inside)
            assert _TOUCHED and max(_TOUCHED) <= window
            per_step.append(sum(_TOUCHED))
            _TOUCHED.clear()
            assert 0 <= grid.coverage_fraction <= 1 and grid.covered_area_m2 >= 0
            assert _TOUCHED == []
            k += 1
    assert per_step[-320:] == per_step[:320]  # the same work at the end as at the start
    assert grid.covered_cells > 0
