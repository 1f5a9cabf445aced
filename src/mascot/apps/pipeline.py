"""Run a validated scenario end to end and write its output folder.

The folder is assembled in a hidden sibling and renamed into place at the end, so a run that
fails (bad input found while wiring, an interrupted simulation) leaves nothing half-written.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel

from mascot.errors import ConfigError
from mascot.metrics.coverage import covered_region, swarm_metrics
from mascot.scenarios.build import build_swarm_mission
from mascot.scenarios.loading import scenario_to_toml
from mascot.scenarios.schema import SwarmPathScenario
from mascot.simulation.results import SwarmResult

__all__ = ["RunOutput", "run_scenario", "simulate"]

ProgressCallback = Callable[[float, float], None]


@dataclass
class RunOutput:
    """What a run produced: the result container, its metrics, and where they were written."""

    result: SwarmResult
    metrics: dict
    out_dir: Path | None = None


def simulate(scenario: BaseModel, progress: ProgressCallback | None = None) -> RunOutput:
    """Build and simulate a scenario; compute its metrics; write nothing."""
    if not isinstance(scenario, SwarmPathScenario):
        raise ConfigError(f"kind: {scenario.kind!r} cannot be run yet")
    mission = build_swarm_mission(scenario)
    result = mission.run(progress)
    metrics = swarm_metrics(
        result, actuation_edges=mission.actuation_edges, transient_s=scenario.metrics.transient_s
    )
    metrics = {"scenario": scenario.name, "seed": scenario.seed, **metrics}
    return RunOutput(result, metrics)


def run_scenario(
    scenario: BaseModel,
    out_dir: str | Path,
    *,
    progress: ProgressCallback | None = None,
    plots: bool | None = None,
    animate: bool | None = None,
) -> RunOutput:
    """Simulate `scenario` and write metrics.json, trace.npz, scenario.resolved.toml, plots."""
    out_dir = Path(out_dir)
    output = simulate(scenario, progress)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod(0o777 & ~umask)  # mkdtemp makes it private; the result folder should not be
    try:
        (tmp / "metrics.json").write_text(
            json.dumps(output.metrics, indent=2, allow_nan=False) + "\n"
        )
        (tmp / "scenario.resolved.toml").write_text(scenario_to_toml(scenario))
        output.result.save(tmp / "trace.npz")
        want_plots = scenario.output.plots if plots is None else plots
        want_gif = scenario.output.animate if animate is None else animate
        if want_plots or want_gif:
            covered = covered_region(output.result)
            if want_plots:
                from mascot.plots.swarm import save_swarm_plots

                save_swarm_plots(output.result, tmp, covered=covered)
            if want_gif:
                from mascot.plots.animation import save_mission_gif

                save_mission_gif(output.result, tmp / "mission.gif")
        if out_dir.exists():
            shutil.rmtree(out_dir)
        os.replace(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    output.out_dir = out_dir
    return output
