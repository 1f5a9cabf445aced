"""Quadrotor-plant targets (issue 20), measured by `mascot bench`.

- the quadrotor plant with 8 drones at 120 Hz (12 ticks of the loop and the physics per
  control step) costs under 10 % of a closed-loop step of experiment C with N = 8 (the agents'
  NMPCs, triggers and the executor, measured on the same machine in the same run);
- the compiled control step against the same component code on NumPy arrays (the reason the
  plant is traced into CasADi);
- the real-time factor of an N = 8 experiment-C run on the quadrotor plant beside the
  kinematic one (reported, no target).
"""

from __future__ import annotations

import time

import numpy as np

from mascot.benchmarks import BenchRow, one_core
from mascot.models.dynamics import VelocityLag
from mascot.run.scenarios import load_scenario
from mascot.runtime.quadrotor import QuadrotorPlant
from mascot.scenarios.files import EXPERIMENTS_DIR

SHARE_TARGET = 0.10
N = 8


def _mission(sets: list[str]):
    from mascot.systems.et_dmpc.build import build_mission

    sc = load_scenario(EXPERIMENTS_DIR / "ch6_expC_n5.toml", [f"swarm.n_agents={N}", *sets])
    return build_mission(sc).run()


def _plant_step_ms(steps: int) -> tuple[float, float]:
    """Median ms of one control step of the compiled plant and of the NumPy component code."""
    rng = np.random.default_rng(0)
    x0 = np.column_stack([rng.uniform(0, 20, (N, 2)), np.full(N, 5.0), np.zeros((N, 3))])
    plant = QuadrotorPlant(VelocityLag(ts=0.1, tau=0.3), x0, ts=0.1)
    u = rng.normal(scale=0.5, size=(steps, N, 3))
    compiled = []
    for k in range(steps):
        t = time.perf_counter()
        plant.actuate(u[k])
        compiled.append(time.perf_counter() - t)
    x, integral = tuple(plant.body_state.T), tuple(plant.integral.T)
    gusts = [(np.zeros(N),) * 3] * plant.substeps
    numpy = []
    for k in range(min(steps, 50)):
        t = time.perf_counter()
        x, integral = plant.step_numpy(x, integral, tuple(u[k].T), gusts)
        numpy.append(time.perf_counter() - t)
    return 1e3 * float(np.median(compiled)), 1e3 * float(np.median(numpy))


def benchmarks(quick: bool = False) -> list[BenchRow]:
    laps = "path.laps=0.25" if quick else "path.laps=1.0"
    with one_core():
        plant_ms, numpy_ms = _plant_step_ms(200 if quick else 1000)
        _mission(["path.laps=0.05"])  # warm: the first mission of a process pays its imports
        model = _mission([laps])
        quad = _mission([laps, 'plant.kind="quadrotor"'])
    steps = len(model.time) - 1
    loop_ms = 1e3 * model.wall_time_s / steps
    sim = float(model.time[-1])
    return [
        BenchRow(
            f"quadrotor plant, N = {N} at 120 Hz, per control step, against the closed-loop "
            f"step of experiment C (N = {N}, the model plant), one core",
            f"median {plant_ms:.3f} ms",
            f"closed-loop step {loop_ms:.2f} ms",
            plant_ms / loop_ms,
            f"< {SHARE_TARGET:.0%} of a closed-loop step",
            plant_ms < SHARE_TARGET * loop_ms,
        ),
        BenchRow(
            "the same plant step, compiled (CasADi, mapped over the drones) against its "
            "component code on NumPy arrays",
            f"median {plant_ms:.3f} ms",
            f"NumPy {numpy_ms:.2f} ms",
            plant_ms / numpy_ms,
            "-",
            True,
        ),
        BenchRow(
            f"experiment C, N = {N}, real-time factor (simulated / wall), quadrotor plant "
            "against the model plant, one core",
            f"quadrotor {sim / quad.wall_time_s:.0f}x (wall {quad.wall_time_s:.1f} s)",
            f"model {sim / model.wall_time_s:.0f}x (wall {model.wall_time_s:.1f} s)",
            quad.wall_time_s / model.wall_time_s,
            "- (reported)",
            True,
        ),
    ]
