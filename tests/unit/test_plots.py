"""Tests of the swarm figures and the mission GIF on a small synthetic mission."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import matplotlib
import numpy as np
import pytest
import shapely
from matplotlib.patches import PathPatch
from PIL import Image

from mascot.plots.animation import _burn_footprints, save_mission_gif
from mascot.plots.swarm import bandwidth_extent, plot_min_distance, recovery_intervals
from mascot.swarm.leader_follower.result import LeaderFollowerResult
from mascot.systems.path_nmpc.plots import (
    _ground_triangles,
    plot_altitude_error,
    plot_coverage_2d,
    plot_fov_snapshots,
    plot_xy_coordinates,
    save_swarm_plots,
)

matplotlib.use("Agg")

TS_S = 0.1
N_SAMPLES = 300
RECOVERY_STEPS = [(120, 160), (280, 299)]  # [start, stop) step indices, the last one at the end


def synthetic_result(seed: int = 0) -> LeaderFollowerResult:
    """3 agents along a sine path; the leader stops and the followers spread during recovery."""
    rng = np.random.default_rng(seed)
    n_steps = N_SAMPLES - 1
    time = TS_S * np.arange(N_SAMPLES)
    recovery = np.zeros(n_steps, dtype=bool)
    for start, stop in RECOVERY_STEPS:
        recovery[start:stop] = True

    speed = np.where(recovery, 0.0, 1.0)  # m/s, leader's progress along x
    s = np.concatenate(([0.0], np.cumsum(speed * TS_S)))
    spread = 1.0 + np.concatenate(([0.0], np.convolve(recovery, np.ones(20) / 10, "same")))
    leader_xy = np.column_stack([s, 4.0 * np.sin(2 * np.pi * s / 20.0)])
    offsets = np.array([[0.0, 0.0], [-3.0, 3.0], [-3.0, -3.0]])
    xy = leader_xy[:, None, :] + spread[:, None, None] * offsets[None]
    z_ref = 6.0 + 2.0 * np.sin(time[:, None] / 5.0 + np.arange(3)[None, :])
    z = z_ref + 2.0 * np.exp(-time[:, None] / 3.0) * (np.arange(3) - 1.0)
    positions = np.concatenate([xy, z[:, :, None]], axis=2)

    path_s = np.linspace(0.0, s[-1] + 2.0, 400)
    return LeaderFollowerResult(
        time=time,
        positions=positions,
        inputs=np.diff(positions, axis=0) / TS_S,
        z_ref=z_ref,
        bandwidth=rng.uniform(500.0, 5000.0, (N_SAMPLES, 3)),
        recovery=recovery,
        path_ref=leader_xy,
        solve_ms=rng.uniform(1.0, 5.0, (n_steps, 3)),
        solver_failed=np.zeros((n_steps, 3), dtype=bool),
        safety_active=np.zeros((n_steps, 3), dtype=bool),
        path_xy=np.column_stack([path_s, 4.0 * np.sin(2 * np.pi * path_s / 20.0)]),
        area_vertices=np.array([[-6.0, -10.0], [30.0, -10.0], [30.0, 10.0], [-6.0, 10.0]]),
        bandwidth_grid=rng.uniform(500.0, 5000.0, (8, 10)),
        actuation_edges=np.array([[0, 1], [0, 2]]),
        messages_sent=np.full(3, 2 * n_steps),
        bytes_sent=np.full(3, 200 * n_steps),
        exchange_rounds=np.full(n_steps, 4),
        ts_s=TS_S,
        aperture_deg=60.0,
        r_safe_m=1.0,
        mission_complete=True,
    )


def covered_area(result: LeaderFollowerResult) -> shapely.Geometry:
    """Union of every square footprint of every sample, m^2."""
    xy = result.positions[:, :, :2].reshape(-1, 2)
    r = result.half_sides.reshape(-1)
    return shapely.union_all(shapely.box(xy[:, 0] - r, xy[:, 1] - r, xy[:, 0] + r, xy[:, 1] + r))


@pytest.fixture(scope="module")
def result() -> LeaderFollowerResult:
    return synthetic_result()


def test_recovery_intervals_are_the_time_spans_of_the_recovery_steps(result):
    # step k holds over [t_k, t_k+1): steps 120..159 -> [12.0, 16.0] s, 280..298 -> [28.0, 29.9] s
    intervals = recovery_intervals(result)
    assert len(intervals) == 2
    np.testing.assert_allclose(intervals, [(12.0, 16.0), (28.0, 29.9)], atol=1e-9)


def test_recovery_intervals_are_empty_without_recovery(result):
    calm = replace(result, recovery=np.zeros_like(result.recovery))
    assert recovery_intervals(calm) == []


def _assert_nontrivial_image(path: Path) -> None:
    with Image.open(path) as image:
        assert image.width > 300 and image.height > 300
        colors = image.convert("RGB").getcolors(maxcolors=1_000_000)
        assert colors is not None and len(colors) > 10


def test_save_swarm_plots_writes_six_nontrivial_pngs(result, tmp_path):
    paths = save_swarm_plots(result, tmp_path / "plots", covered=covered_area(result))
    names = {
        "trajectories_3d.png",
        "coverage_2d.png",
        "altitude_error.png",
        "xy_coordinates.png",
        "fov_snapshots.png",
        "min_distance.png",
    }
    assert {p.name for p in paths} == names
    for path in paths:
        assert path.parent == tmp_path / "plots"
        _assert_nontrivial_image(path)


def test_save_swarm_plots_without_covered_area_or_recovery(result, tmp_path):
    calm = replace(result, recovery=np.zeros_like(result.recovery))
    paths = save_swarm_plots(calm, tmp_path)
    assert len(paths) == 6
    for path in paths:
        _assert_nontrivial_image(path)


def test_save_mission_gif_writes_an_animation(result, tmp_path):
    path = save_mission_gif(result, tmp_path / "mission.gif", max_frames=20)
    with Image.open(path) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == 20  # 300 samples subsampled to exactly max_frames
        assert gif.width > 300 and gif.height > 300


def test_gif_raster_covers_the_footprints_to_within_one_cell():
    """The burnt cells contain every footprint and reach at most one cell diagonal beyond
    them (compared with the exact shapely union)."""
    rng = np.random.default_rng(5)
    centres = rng.uniform(2.0, 18.0, (12, 2))
    half = rng.uniform(0.3, 2.5, 12)
    cell = 0.05  # m
    origin = np.array([-1.0, -2.0])
    mask = np.zeros((int(25 / cell), int(21 / cell)), bool)  # (ny, nx): y spans 25 m, x 21 m
    _burn_footprints(mask, origin, cell, centres, half)
    union = shapely.union_all(
        shapely.box(*(centres - half[:, None]).T, *(centres + half[:, None]).T)
    )
    iy, ix = np.nonzero(mask)
    cells = shapely.box(
        origin[0] + ix * cell,
        origin[1] + iy * cell,
        origin[0] + (ix + 1) * cell,
        origin[1] + (iy + 1) * cell,
    )
    burnt = shapely.union_all(cells)
    assert burnt.buffer(1e-9).contains(union)
    assert union.buffer(cell * np.sqrt(2) + 1e-9).contains(burnt)


def test_xy_coordinates_put_x_on_top_y_below_and_shade_the_recovery(result):
    fig = plot_xy_coordinates(result)
    for dim, ax in enumerate(fig.axes[:2]):
        lines = [ln for ln in ax.lines if ln.get_label() in ("leader (0)", "agent 1", "agent 2")]
        assert len(lines) == 3
        for i, line in enumerate(lines):
            np.testing.assert_allclose(line.get_xdata(), result.time)
            np.testing.assert_allclose(line.get_ydata(), result.positions[:, i, dim])
        spans = sorted((p.get_x(), p.get_x() + p.get_width()) for p in ax.patches)
        np.testing.assert_allclose(spans, [(12.0, 16.0), (28.0, 29.9)], atol=1e-9)


def test_altitude_error_is_the_decaying_offset_of_the_synthetic_mission(result):
    # synthetic_result flies z = z_ref + 2 exp(-t / 3 s) (i - 1) m.
    ax = plot_altitude_error(result).axes[0]
    lines = [ln for ln in ax.lines if ln.get_label() in ("leader (0)", "agent 1", "agent 2")]
    assert len(lines) == 3
    for i, line in enumerate(lines):
        expected = 2.0 * np.exp(-result.time / 3.0) * (i - 1.0)
        np.testing.assert_allclose(line.get_ydata(), expected, atol=1e-9)  # 1 nm


def test_min_distance_is_the_closest_planar_pair(result):
    ax = plot_min_distance(result).axes[0]
    (line,) = [ln for ln in ax.lines if ln.get_label() == "min. pairwise distance"]
    # Pair by pair in the plane; the agents fly at different altitudes, so a 3-D distance
    # would differ.
    xy = result.positions[:, :, :2]
    pairs = [(0, 1), (0, 2), (1, 2)]
    brute = np.min([np.hypot(*(xy[:, a] - xy[:, b]).T) for a, b in pairs], axis=0)
    np.testing.assert_allclose(line.get_ydata(), brute, atol=1e-9)
    (limit,) = [ln for ln in ax.lines if "R_{safe}" in ln.get_label()]
    np.testing.assert_allclose(limit.get_ydata(), [2.0, 2.0])  # 2 R_safe, R_safe = 1 m


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def test_coverage_2d_leaves_holes_open_and_centres_the_bandwidth_pixels(result):
    # A 20 x 10 m area with a 5 x 4 m hole, and a separate 3 x 6 m patch: 198 m^2.
    covered = shapely.union_all(
        [
            shapely.box(0.0, -5.0, 20.0, 5.0).difference(shapely.box(5.0, -2.0, 10.0, 2.0)),
            shapely.box(22.0, -3.0, 25.0, 3.0),
        ]
    )
    ax = plot_coverage_2d(result, covered).axes[0]
    patches = [p for p in ax.patches if isinstance(p, PathPatch)]
    # Filled with the nonzero rule, the area is the sum of the rings' signed areas: holes
    # wound the other way subtract (a hole wound like its exterior would be filled: 238 m^2).
    rings = [r for p in patches for r in p.get_path().to_polygons()]
    assert sum(_signed_area(r) for r in rings) == pytest.approx(198.0, abs=1e-9)
    # 10 x 8 nodes over x in [-6, 30] m, y in [-10, 10] m: pixels 4 m by 20/7 m centred on them.
    (image,) = ax.images
    np.testing.assert_allclose(image.get_extent(), [-8.0, 32.0, -10 - 10 / 7, 10 + 10 / 7])


def test_bandwidth_pixels_sit_on_the_nodes_when_the_cell_does_not_divide_the_area(result):
    # 100 x 60 m with 25 m cells: nodes x = 0..100 (5), y = 0..75 (4), the last row beyond ymax.
    grid = np.random.default_rng(2).uniform(500.0, 5000.0, (4, 5))
    area = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 60.0], [0.0, 60.0]])
    wide = replace(result, area_vertices=area, bandwidth_grid=grid, bandwidth_cell_m=25.0)
    assert bandwidth_extent(wide) == pytest.approx((-12.5, 112.5, -12.5, 87.5))
    (image,) = plot_coverage_2d(wide).axes[0].images
    np.testing.assert_allclose(image.get_extent(), [-12.5, 112.5, -12.5, 87.5])
    # A trace written before the spacing was stored (nan): its last nodes on xmax, ymax.
    old = replace(wide, bandwidth_cell_m=float("nan"))
    assert bandwidth_extent(old) == pytest.approx((-12.5, 112.5, -10.0, 70.0))


def test_3d_ground_tiles_cover_the_area_and_not_its_holes():
    covered = shapely.box(0.0, 0.0, 20.0, 10.0).difference(shapely.box(5.0, 2.0, 10.0, 6.0))
    triangles = _ground_triangles(covered)
    area = sum(abs(_signed_area(t[:, :2])) for t in triangles)
    assert area == pytest.approx(180.0, abs=1e-9)  # 200 - 20 m^2
    assert all(np.all(t[:, 2] == 0.0) for t in triangles)  # on the ground plane
    hole = shapely.box(5.0, 2.0, 10.0, 6.0)
    centroids = shapely.points([t[:, :2].mean(axis=0) for t in triangles])
    assert not np.any(shapely.contains(hole, centroids))


def test_fov_snapshots_pick_the_middle_of_tracking_and_the_widest_recovery(result):
    legend = [t.get_text() for t in plot_fov_snapshots(result).axes[0].get_legend().get_texts()]
    # Tracking runs are steps [0, 120) and [160, 280), equally long: the later one's middle,
    # step (160 + 279) // 2 = 219, t = 21.9 s.
    assert "tracking, t = 21.9 s" in legend
    # Recovery: in the longest run, steps [120, 160), the sample where the swarm is widest.
    (label,) = [t for t in legend if t.startswith("recovery")]
    k = int(round(float(label.split("t = ")[1].removesuffix(" s")) / TS_S))
    assert 120 <= k < 160
    xy = result.positions[:, :, :2]
    width = np.max(np.linalg.norm(xy[:, :, None] - xy[:, None], axis=-1), axis=(1, 2))
    assert width[k] == pytest.approx(width[120:160].max(), abs=1e-9)
    assert width[k] > width[120] + 1.0  # the followers really spread, by over 1 m
    calm = replace(result, recovery=np.zeros_like(result.recovery))
    assert "never entered recovery" in plot_fov_snapshots(calm).axes[0].get_title()
