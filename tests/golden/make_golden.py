"""Write the golden traces the agent runtime must reproduce (tests/integration/test_golden.py).

They were made once, by the centralised mission loops that preceded the runtime (commit
d34943c), with `python tests/golden/make_golden.py`; rerunning it on later code rewrites them
from that code, so do it only for a deliberate change of the closed loop, and say so.

The ch. 4 traces were rewritten twice since, each time on purpose:

- issue 11: the agents saturate their commands to the input box and the rate bound exactly
  (`CoverageAgent._saturate`), where the QP had met them to 1e-9 m/s; the chaotic ch. 4 loop
  carries that to 8 cm within 30 s;
- issue 16: the ch. 4 NMPC (4.13) is stated in stage form (`controllers.coverage_nmpc.
  coverage_ocp`) and solved through the one `Mpc`: the same problem (its converged optimum is
  the old hand-condensed one's, `tests/unit/test_benchmark_baselines.py`), another
  floating-point order and RTI warm start (the epigraph variables shift with the inputs), which
  the loop amplifies from 1e-12 after 10 s to 0.5 m after 30 s. The ch. 4 traces are now 10 s
  long: another CPU's libm and SIMD paths change the same round-off (an AMD EPYC and the
  machine that made the earlier traces agreed to 1e-9 m for 15 s only), and a trace that only
  one machine reproduces tests nothing. A third ch. 4 trace starts the followers 4.2 m from the
  leader, so the safety filter acts in it. The ch. 7 traces did not change (its loop is
  contractive) and stay 30 s long.

The ch. 6 traces (10 s of experiments A and B, event-triggered) were made in issue 18 by the
code before `formation.feedforward` existed (commit 1c72898's agents and NMPC): with the
key off, the closed loop must be that one.
"""

import dataclasses
from pathlib import Path

import numpy as np

from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.systems.et_dmpc.build import build_mission
from mascot.systems.grid.build import build_grid_mission
from mascot.systems.path_nmpc.build import build_swarm_mission

HERE = Path(__file__).parent

# name -> (scenario, overrides, builder, fields kept)
CH4_FIELDS = ("positions", "inputs", "z_ref", "recovery", "safety_active", "solver_failed")
CH6_FIELDS = ("positions", "inputs", "broadcast")


def ch6_10s(sc):
    """The first 10 s (100 steps) of a ch. 6 mission."""
    return dataclasses.replace(build_mission(sc), steps=100)


# The ch. 6 readings before issue 18 (its defaults since).
CH6_BEFORE = [
    "formation.feedforward=false",
    "nmpc.reachable_set=false",
    'comm.padding="hold"',
    "swarm.start_margin_m=0",
    "path.lane_spacing_m=10",
]

GOLDEN = {
    "ch6_expA_n5_10s": ("ch6_expA_n5.toml", CH6_BEFORE, ch6_10s, CH6_FIELDS),
    "ch6_expB_n5_10s": ("ch6_expB_n5.toml", CH6_BEFORE, ch6_10s, CH6_FIELDS),
    "ch4_sine_n5_10s": (
        "ch4_sine_n5.toml",
        ["simulation.max_time_s=10"],
        build_swarm_mission,
        CH4_FIELDS,
    ),
    "ch4_sine_n5_recovery_10s": (  # followers start far apart: recovery, then tracking
        "ch4_sine_n5.toml",
        ["simulation.max_time_s=10", "swarm.initial_spacing_m=12"],
        build_swarm_mission,
        CH4_FIELDS,
    ),
    "ch4_sine_n5_close_10s": (  # followers start near 2 R_safe: the safety filter acts
        "ch4_sine_n5.toml",
        ["simulation.max_time_s=10", "swarm.initial_spacing_m=4.2"],
        build_swarm_mission,
        CH4_FIELDS,
    ),
    "ch7_grid_n9_30s": (
        "ch7_grid_n9.toml",
        ["simulation.max_time_s=30"],
        build_grid_mission,
        ("positions", "references"),
    ),
    "ch7_grid_n9_rendezvous": (
        "ch7_grid_n9.toml",
        ["simulation.max_time_s=20", 'grid.start="random"', "grid.start_box_m=24"],
        build_grid_mission,
        ("positions", "references", "mission_start"),
    ),
}


def main() -> None:
    for old in HERE.glob("ch4_*.npz"):  # the ch. 4 traces are replaced, not added to
        old.unlink()
    for name, (file, overrides, build, keep) in GOLDEN.items():
        result = build(load_scenario(EXPERIMENTS_DIR / file, overrides)).run()
        np.savez_compressed(HERE / f"{name}.npz", **{k: getattr(result, k) for k in keep})
        print(name, result.positions.shape)


if __name__ == "__main__":
    main()
