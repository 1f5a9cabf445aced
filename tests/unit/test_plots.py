"""Tests of the swarm figures and the mission GIF on a small synthetic mission."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import matplotlib
import numpy as np
import pytest
import shapely
from PIL import Image

from mascot.plots.animation import save_mission_gif
from mascot.plots.swarm import recovery_intervals, save_swarm_plots
from mascot.simulation.results import SwarmResult

matplotlib.use("Agg")

TS_S = 0.1
N_SAMPLES = 300
RECOVERY_STEPS = [(120, 160), (280, 299)]  # [start, stop) step indices, the last one at the end


def synthetic_result(seed: int = 0) -> SwarmResult:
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
    return SwarmResult(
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
        area_bounds=np.array([-6.0, -10.0, 30.0, 10.0]),
        bandwidth_grid=rng.uniform(500.0, 5000.0, (8, 10)),
        ts_s=TS_S,
        aperture_deg=60.0,
        r_safe_m=1.0,
        mission_complete=True,
    )


def covered_area(result: SwarmResult) -> shapely.Geometry:
    """Union of every square footprint of every sample, m^2."""
    xy = result.positions[:, :, :2].reshape(-1, 2)
    r = result.half_sides.reshape(-1)
    return shapely.union_all(shapely.box(xy[:, 0] - r, xy[:, 1] - r, xy[:, 0] + r, xy[:, 1] + r))


@pytest.fixture(scope="module")
def result() -> SwarmResult:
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
        assert 1 < gif.n_frames <= 20
        assert gif.width > 300 and gif.height > 300
