"""Write the golden traces the agent runtime must reproduce (tests/integration/test_golden.py).

They were made once, by the centralised mission loops that preceded the runtime (commit
d34943c), with `python tests/golden/make_golden.py`; rerunning it on later code rewrites them
from that code, so do it only for a deliberate change of the closed loop, and say so.

The two ch. 4 traces were rewritten once since (issue 11): the agents now saturate their
commands to the input box and the rate bound exactly (`CoverageAgent._saturate`), where the
QP had met them to 1e-9 m/s; the chaotic ch. 4 loop carries that to 8 cm within 30 s.
"""

from pathlib import Path

import numpy as np

from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.systems.grid.build import build_grid_mission
from mascot.systems.path_nmpc.build import build_swarm_mission

HERE = Path(__file__).parent

# name -> (scenario, overrides, builder, fields kept)
GOLDEN = {
    "ch4_sine_n5_30s": (
        "ch4_sine_n5.toml",
        ["simulation.max_time_s=30"],
        build_swarm_mission,
        ("positions", "inputs", "z_ref", "recovery", "safety_active", "solver_failed"),
    ),
    "ch4_sine_n5_recovery_30s": (  # followers start far apart: recovery, then tracking
        "ch4_sine_n5.toml",
        ["simulation.max_time_s=30", "swarm.initial_spacing_m=12"],
        build_swarm_mission,
        ("positions", "inputs", "z_ref", "recovery", "safety_active", "solver_failed"),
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
    for name, (file, overrides, build, keep) in GOLDEN.items():
        result = build(load_scenario(EXPERIMENTS_DIR / file, overrides)).run()
        np.savez_compressed(HERE / f"{name}.npz", **{k: getattr(result, k) for k in keep})
        print(name, result.positions.shape)


if __name__ == "__main__":
    main()
