"""Run a validated scenario end to end and write its output folder.

The folder is checked before the simulation starts and assembled in a hidden sibling that is
renamed into place at the end (`apps.folders`), so a run that fails (bad input found while
wiring, an interrupted simulation) leaves nothing half-written and never deletes a user's file.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel

from mascot.errors import ConfigError
from mascot.run.folders import check_output_folder, staged_folder
from mascot.run.registry import runner_for
from mascot.scenarios.loading import scenario_to_toml
from mascot.specs.system import ProgressCallback

__all__ = ["RunOutput", "read_run", "run_scenario", "scenario_sha256", "simulate"]


@dataclass
class RunOutput:
    """What a run produced: the result container, its metrics, and where they were written."""

    result: object  # SwarmResult, GridResult or MicrogridResult
    metrics: dict
    out_dir: Path | None = None


def read_run(folder: str | Path) -> tuple[BaseModel, object]:
    """(scenario, result) of a run folder written by `run_scenario`."""
    from mascot.run.scenarios import load_scenario

    folder = Path(folder)
    scenario = load_scenario(folder / "scenario.resolved.toml")
    return scenario, runner_for(scenario).read(folder / "trace.npz")


def simulate(scenario: BaseModel, progress: ProgressCallback | None = None) -> RunOutput:
    """Build and simulate a scenario; compute its metrics; write nothing."""
    result, metrics = runner_for(scenario).simulate(scenario, progress)
    return RunOutput(result, {"scenario": scenario.name, "seed": scenario.seed, **metrics})


def scenario_sha256(scenario: BaseModel) -> str:
    """Hash of the fully resolved scenario: two runs with the same hash are the same run."""
    return hashlib.sha256(scenario_to_toml(scenario).encode()).hexdigest()


def run_scenario(
    scenario: BaseModel,
    out_dir: str | Path,
    *,
    progress: ProgressCallback | None = None,
    plots: bool | None = None,
    animate: bool | None = None,
    overwrite: bool = False,
) -> RunOutput:
    """Simulate `scenario` and write metrics.json, trace.npz, scenario.resolved.toml, plots.

    Every check (the scenario's, the output folder's) runs before the simulation starts.
    """
    out_dir = Path(out_dir)
    runner = runner_for(scenario)
    want_plots = scenario.output.plots if plots is None else plots
    want_gif = getattr(scenario.output, "animate", False) if animate is None else animate
    if want_gif and not runner.animates:
        raise ConfigError(f"--animate: {scenario.kind} scenarios have no animation")
    runner.check(scenario)
    check_output_folder(out_dir, overwrite=overwrite)
    output = simulate(scenario, progress)
    digest = scenario_sha256(scenario)
    with staged_folder(out_dir, kind="run", overwrite=overwrite, scenario_sha256=digest) as tmp:
        (tmp / "metrics.json").write_text(
            json.dumps(output.metrics, indent=2, allow_nan=False) + "\n"
        )
        (tmp / "scenario.resolved.toml").write_text(scenario_to_toml(scenario))
        output.result.save(tmp / "trace.npz")
        if want_plots:
            runner.plot(scenario, output.result, tmp)
        if want_gif:
            output.result.animate(tmp / "mission.gif")
    output.out_dir = out_dir
    return output
