"""Tests of the ch. 5 figures (`systems.online_planner.plots`) on a short real mission."""

from __future__ import annotations

from dataclasses import replace

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.image import AxesImage
from matplotlib.patches import Rectangle
from PIL import Image

from mascot.plots.swarm import bandwidth_extent
from mascot.run.scenarios import load_scenario
from mascot.systems.online_planner.build import build_coverage_mission
from mascot.systems.online_planner.metrics import coverage_grid
from mascot.systems.online_planner.plots import (
    N_SNAPSHOTS,
    plot_altitude_tracking,
    plot_coverage_map,
    plot_coverage_time,
    plot_planner,
    save_coverage_plots,
    snapshot_samples,
    turning_intervals,
    union_height,
)
from mascot.systems.online_planner.result import CoverageResult

matplotlib.use("Agg")

CELL_M = 0.5
SCENARIO = """\
name = "test_ch5_plots"
kind = "swarm"
strategy = "online_planner"
seed = 1
[area]
vertices = [[0, 0], [100, 0], [100, 60], [0, 60]]
[swarm]
n_agents = 3
"""
FILES = ("coverage_map.png", "coverage_time.png", "altitude.png", "planner.png", "min_distance.png")


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenario") / "rect3.toml"
    path.write_text(SCENARIO)
    return load_scenario(path, ["simulation.max_time_s=60"])


@pytest.fixture(scope="module")
def result(scenario) -> CoverageResult:
    """A 60-s mission of 3 agents over a 100 x 60 m rectangle (one turn, never completed)."""
    return build_coverage_mission(scenario).run()


@pytest.fixture(scope="module")
def grid(result):
    return coverage_grid(result, cell_m=CELL_M)


def _by_gid(fig: Figure, gid: str):
    (artist,) = fig.findobj(lambda a: a.get_gid() == gid)
    return artist


def _with_agents(result: CoverageResult, n: int) -> CoverageResult:
    """`result` with agents 1.. repeated (shifted 1 m along x each) up to n agents."""
    idx = [0, *[1 + (i % (result.n_agents - 1)) for i in range(n - 1)]]
    shift = np.zeros((n, 3))
    shift[:, 0] = np.arange(n) * (np.array(idx) != np.arange(n))
    per_agent = {
        name: getattr(result, name)[:, idx]
        for name in ("inputs", "bandwidth", "z_ref", "solve_ms", "solver_failed", "safety_active")
    }
    return replace(
        result,
        positions=result.positions[:, idx] + shift,
        messages_sent=result.messages_sent[idx],
        bytes_sent=result.bytes_sent[idx],
        **per_agent,
    )


# -- helpers ------------------------------------------------------------------------------------


def test_union_height_spans_every_footprint(result):
    y, half = result.positions[:, :, 1], result.half_sides
    height = union_height(result)
    assert height.shape == result.time.shape
    k = len(result.time) // 2
    expected = max(y[k] + half[k]) - min(y[k] - half[k])
    assert height[k] == pytest.approx(expected)
    assert np.all(height >= 2 * half.max(axis=1) - 1e-9)


def test_turning_intervals_follow_the_turning_steps(result):
    turning = np.zeros(len(result.time) - 1, dtype=bool)
    turning[10:20] = turning[50:51] = True
    intervals = turning_intervals(replace(result, turning=turning))
    ts = result.ts_s
    np.testing.assert_allclose(intervals, [(10 * ts, 20 * ts), (50 * ts, 51 * ts)])
    assert turning_intervals(replace(result, turning=np.zeros_like(turning))) == []


def test_snapshot_samples_span_the_mission(result):
    samples = snapshot_samples(result)
    assert len(samples) == N_SNAPSHOTS
    assert samples[0] == 0 and samples[-1] == len(result.time) - 1
    assert np.all(np.diff(samples) > 0)


def test_bandwidth_extent_puts_the_pixels_on_the_nodes(result, scenario):
    """The grid's nodes are bandwidth.cell_m apart from (xmin, ymin), its last row beyond ymax:
    the trace stores the scenario's spacing, not (ymax - ymin) / (ny - 1)."""
    cell = scenario.bandwidth.cell_m
    assert result.bandwidth_cell_m == cell
    ny, nx = result.bandwidth_grid.shape
    assert (ny - 1) * cell > 60.0  # the case where ymax does not fall on a node
    expected = (-cell / 2, (nx - 1) * cell + cell / 2, -cell / 2, (ny - 1) * cell + cell / 2)
    assert bandwidth_extent(result) == pytest.approx(expected)
    other = replace(result, bandwidth_cell_m=20.0)
    assert bandwidth_extent(other)[1] == pytest.approx((nx - 1) * 20.0 + 10.0)


# -- figures ------------------------------------------------------------------------------------


def test_coverage_map_draws_the_raster_the_paths_and_the_fovs(result, grid):
    fig = plot_coverage_map(result, grid)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert len(fig.axes) == 2  # the map and the bandwidth colorbar

    covered = _by_gid(fig, "covered")
    assert isinstance(covered, AxesImage)
    ny, nx = grid.shape
    raster = (grid.x0, grid.x0 + nx * grid.cell_m, grid.y0, grid.y0 + ny * grid.cell_m)
    assert covered.get_extent() == pytest.approx(raster)
    alpha = np.asarray(covered.get_array())[:, :, 3]
    np.testing.assert_array_equal(alpha > 0, grid.covered_mask())  # only the covered cells

    field = _by_gid(fig, "bandwidth")
    np.testing.assert_array_equal(field.get_array(), result.bandwidth_grid)
    assert field.get_extent() == pytest.approx(bandwidth_extent(result))
    assert field.get_clip_path() is not None  # drawn inside the target area only

    planned = _by_gid(fig, "planned path")
    np.testing.assert_array_equal(planned.get_xydata(), result.path_ref)
    assert planned.get_linestyle() == "--"
    area = _by_gid(fig, "area").get_xydata()
    np.testing.assert_array_equal(area[:-1], result.area_vertices)
    np.testing.assert_array_equal(area[-1], area[0])  # closed outline

    trails = [_by_gid(fig, f"trail {i}") for i in range(result.n_agents)]
    assert trails[0].get_linewidth() > max(t.get_linewidth() for t in trails[1:])
    np.testing.assert_array_equal(trails[1].get_xydata()[-1], result.positions[-1, 1, :2])
    np.testing.assert_array_equal(_by_gid(fig, "start").get_xydata()[0], result.positions[0, 0, :2])
    np.testing.assert_array_equal(_by_gid(fig, "end").get_xydata()[0], result.positions[-1, 0, :2])
    assert _by_gid(fig, "end").get_marker() == "*"

    squares = [p for p in ax.patches if isinstance(p, Rectangle)]
    assert len(squares) == N_SNAPSHOTS * result.n_agents
    k, r = snapshot_samples(result)[-1], result.half_sides[-1, 0]
    assert squares[-result.n_agents].get_width() == pytest.approx(2 * r)
    assert squares[-result.n_agents].get_xy() == pytest.approx(result.positions[k, 0, :2] - r)
    assert f"{100 * grid.coverage_fraction:.1f} %" in ax.get_title()
    assert f"N = {result.n_agents}" in ax.get_title()
    assert ax.get_aspect() == 1.0


def test_coverage_map_thins_long_trails(result, grid):
    long = replace(result, positions=np.repeat(result.positions, 10, axis=0))
    long = replace(long, time=np.arange(len(long.positions)) * result.ts_s)
    fig = plot_coverage_map(long, grid)
    trail = _by_gid(fig, "trail 0")
    assert len(trail.get_xdata()) <= 3000
    np.testing.assert_array_equal(trail.get_xydata()[-1], long.positions[-1, 0, :2])


def test_coverage_time_draws_the_series_and_the_turns(result, grid):
    fig = plot_coverage_time(result, grid)
    assert isinstance(fig, Figure)
    line = _by_gid(fig, "coverage")
    np.testing.assert_array_equal(line.get_xdata(), result.time)
    np.testing.assert_allclose(line.get_ydata(), 100 * grid.coverage_series(len(result.time)))
    assert line.get_ydata()[-1] == pytest.approx(100 * grid.coverage_fraction)
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert ("turning" in labels) == bool(result.turning.any())


def test_coverage_time_shades_each_turn(result, grid):
    turning = np.zeros(len(result.time) - 1, dtype=bool)
    turning[100:150] = turning[300:320] = True
    fig = plot_coverage_time(replace(result, turning=turning), grid)
    ax = fig.axes[0]
    assert ax.get_legend_handles_labels()[1].count("turning") == 1
    assert len(ax.patches) == 2  # one span per turn (no recovery here)


def test_altitude_tracking_has_one_panel_per_agent(result):
    fig = plot_altitude_tracking(result)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == result.n_agents
    for i, ax in enumerate(fig.axes):
        lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]
        z_ref, z = lines
        np.testing.assert_allclose(z.get_ydata(), result.positions[:, i, 2])
        np.testing.assert_allclose(z_ref.get_ydata(), result.z_ref[:, i])
        bounds = sorted(ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_linestyle() == "--")
        assert bounds == [6.0, 15.0]
    assert fig.axes[0].get_shared_x_axes().joined(fig.axes[0], fig.axes[-1])
    assert fig.axes[0].get_shared_y_axes().joined(fig.axes[0], fig.axes[-1])


def test_altitude_tracking_grid_of_many_agents(result):
    """Seven agents: a 4 x 2 grid, the empty cell removed, the panel above it labelled."""
    fig = plot_altitude_tracking(_with_agents(result, 7), z_bounds=(4.0, 20.0))
    assert len(fig.axes) == 7
    last_left, last_right = fig.axes[6], fig.axes[5]
    assert last_left.get_xlabel() == last_right.get_xlabel() == "time [s]"
    bounds = sorted(ln.get_ydata()[0] for ln in last_left.get_lines() if ln.get_linestyle() == "--")
    assert bounds == [4.0, 20.0]
    no_bounds = plot_altitude_tracking(result, z_bounds=None)
    assert not [ln for ln in no_bounds.axes[0].get_lines() if ln.get_linestyle() == "--"]


def test_planner_draws_the_overlap_band_and_the_union_height(result):
    fig = plot_planner(result, l_thr_pct=25.0, h_thr_pct=55.0)
    assert isinstance(fig, Figure)
    ax_p, ax_h = fig.axes
    overlap = _by_gid(fig, "overlap")
    np.testing.assert_array_equal(overlap.get_xdata(), result.time[:-1])
    np.testing.assert_array_equal(overlap.get_ydata(), result.planner_p)
    (band,) = [p for p in ax_p.patches if p.get_label().startswith("band")]
    assert (band.get_y(), band.get_y() + band.get_height()) == pytest.approx((25.0, 55.0))
    assert "[25, 55] %" in band.get_label()
    height = _by_gid(fig, "union height")
    np.testing.assert_allclose(height.get_ydata(), union_height(result))
    default = plot_planner(result)
    assert any("[20, 60] %" in label for label in default.axes[0].get_legend_handles_labels()[1])


def test_save_coverage_plots_writes_the_five_figures(result, grid, tmp_path):
    out = tmp_path / "run"
    assert save_coverage_plots(result, out, cell_m=CELL_M) is None
    assert sorted(p.name for p in out.iterdir()) == sorted(FILES)
    for name in FILES:
        with Image.open(out / name) as image:
            assert image.format == "PNG" and min(image.size) > 300
    again = tmp_path / "again"
    save_coverage_plots(result, again, cell_m=CELL_M, grid=grid)
    assert sorted(p.name for p in again.iterdir()) == sorted(FILES)
