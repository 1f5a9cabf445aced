"""Ch. 5 coverage bookkeeping (`mascot.metrics.coverage_grid`), measured by `mascot bench`.

A synthetic mission: 10 drones in a line across their heading (half sides 10-20 m, jittering
with the altitude) sweep a 200 x 150 m rectangle lawnmower-like, three lanes, 5,000 steps
(0.14 m a step: 1.4 m/s at Ts = 0.1 s). Every step does what the online planner of Sec. 5.3
needs: `add_squares` of the current footprints and two `fraction` calls on the union shape
shifted 2 m ahead (overlap with what earlier steps covered; overlap with the region above the
area's upper border). The median cost per step over the first and the last 500 steps must be
flat (ratio ~1: it depends on the footprints' sizes, not on the mission length). The baseline,
measured in the same run on the same mission, is a shapely union grown incrementally
(`covered = covered.union(step_union)`, step_union the union_all of the step's boxes), whose
cost grows with the vertices the covered region accumulates.
"""

from __future__ import annotations

import time

import numpy as np
import shapely

from mascot.benchmarks import BenchRow, one_core
from mascot.metrics.coverage_grid import CoverageGrid

FLAT_TARGET = 1.5  # last / first 500 steps, median cost per step
N_DRONES = 10
WIDTH_M, HEIGHT_M = 200.0, 150.0
LANES = 3
LOOKAHEAD_M = 2.0


def mission(n_steps: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres (T, N, 2) m, half sides (T, N) m and unit headings (T, 2) of the synthetic
    lawnmower mission: the formation's centre runs at constant speed along the boustrophedon
    (0, y1) -> (200, y1) -> (200, y2) -> (0, y2) -> (0, y3) -> (200, y3), y_i the lane centres;
    each drone has a GPS-like jitter of 0.2 m and an altitude (half-side) ripple of +-1 m."""
    rng = np.random.default_rng(seed)
    lane = HEIGHT_M / LANES
    ys = lane * (np.arange(LANES) + 0.5)
    corners = []
    for i, y in enumerate(ys):
        xs = (0.0, WIDTH_M) if i % 2 == 0 else (WIDTH_M, 0.0)
        corners += [(xs[0], y), (xs[1], y)]
    corners = np.array(corners)
    seg = np.diff(corners, axis=0)
    length = np.linalg.norm(seg, axis=1)
    s = np.linspace(0.0, length.sum(), n_steps)
    k = np.clip(np.searchsorted(np.cumsum(length), s, side="right"), 0, len(seg) - 1)
    start = np.concatenate([[0.0], np.cumsum(length)])[k]
    heading = seg[k] / length[k, None]
    centre = corners[k] + heading * (s - start)[:, None]
    offsets = np.linspace(-lane * 0.4, lane * 0.4, N_DRONES)  # across the lanes (along y)
    centres = centre[:, None, :] + np.stack([np.zeros(N_DRONES), offsets], axis=1)[None]
    centres += rng.normal(0.0, 0.2, centres.shape)
    base = rng.uniform(11.0, 19.0, N_DRONES)
    phase = rng.uniform(0, 2 * np.pi, N_DRONES)
    t = np.arange(n_steps)[:, None]
    half = np.clip(base + np.sin(2 * np.pi * t / 97.0 + phase), 10.0, 20.0)
    return centres, half, heading


def _grid_costs(centres, half, heading) -> tuple[np.ndarray, CoverageGrid]:
    area = shapely.box(0.0, 0.0, WIDTH_M, HEIGHT_M)
    grid = CoverageGrid(area, cell_m=0.25, margin_m=20.0)
    ny, nx = grid.shape
    above = grid.mask_of(
        shapely.box(grid.x0, HEIGHT_M, grid.x0 + nx * grid.cell_m, grid.y0 + ny * grid.cell_m),
        boundary=False,
    )
    cost = np.empty(len(centres))
    for k in range(len(centres)):
        t0 = time.perf_counter()
        grid.add_squares(k, centres[k], half[k])
        ahead = centres[k] + LOOKAHEAD_M * heading[k]
        grid.fraction(ahead, half[k], covered_before=k)
        grid.fraction(ahead, half[k], mask=above)
        cost[k] = time.perf_counter() - t0
    return cost, grid


def _shapely_costs(centres, half) -> tuple[np.ndarray, shapely.Geometry]:
    covered = shapely.Polygon()
    cost = np.empty(len(centres))
    for k in range(len(centres)):
        t0 = time.perf_counter()
        c, r = centres[k], half[k]
        boxes = shapely.box(c[:, 0] - r, c[:, 1] - r, c[:, 0] + r, c[:, 1] + r)
        covered = covered.union(shapely.union_all(boxes))
        cost[k] = time.perf_counter() - t0
    return cost, covered


def benchmarks(quick: bool = False) -> list[BenchRow]:
    n_steps, window = (2000, 250) if quick else (5000, 500)
    centres, half, heading = mission(n_steps)
    with one_core():
        grid_cost, grid = _grid_costs(centres, half, heading)
        poly_cost, covered = _shapely_costs(centres, half)
    g0, g1 = (1e3 * float(np.median(c)) for c in (grid_cost[:window], grid_cost[-window:]))
    p0, p1 = (1e3 * float(np.median(c)) for c in (poly_cost[:window], poly_cost[-window:]))
    exact = covered.intersection(grid.area).area / grid.area.area
    span = f"{window} of {n_steps:,} steps"
    return [
        BenchRow(
            f"ch5 coverage grid per step (add_squares + 2 fraction, N={N_DRONES}), "
            f"last vs first {span}",
            f"last {g1:.3f} ms (coverage {100 * grid.coverage_fraction:.2f} %, "
            f"shapely {100 * exact:.2f} %)",
            f"first {g0:.3f} ms",
            g1 / g0,
            f"<= {FLAT_TARGET:g} (flat in the mission length)",
            g1 / g0 <= FLAT_TARGET,
        ),
        BenchRow(
            f"ch5 baseline: shapely union grown per step, last vs first {span}",
            f"last {p1:.3f} ms ({shapely.get_num_coordinates(covered):,} vertices at the end)",
            f"first {p0:.3f} ms",
            p1 / p0,
            "reference (grows with the mission)",
            True,
        ),
        BenchRow(
            f"ch5 coverage grid vs shapely union per step, last {window} steps",
            f"grid {g1:.3f} ms (add + 2 fraction)",
            f"shapely {p1:.3f} ms (union only)",
            g1 / p1,
            "reference",
            True,
        ),
    ]
