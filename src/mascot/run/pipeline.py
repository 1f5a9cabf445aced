"""Run a validated scenario end to end and write its output folder.

Every check is made before the simulation starts (`prepare_run`: the mission is built, the
output folder checked), and the folder is assembled in a hidden sibling that is renamed into
place at the end (`run.folders`), so a run that fails (bad input found while wiring, an
interrupted simulation) leaves nothing half-written and never deletes a user's file.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel

from mascot.errors import ConfigError
from mascot.run.folders import check_output_folder, staged_folder
from mascot.run.registry import runner_for
from mascot.scenarios.loading import scenario_to_toml
from mascot.specs.system import ProgressCallback, Startable

__all__ = [
    "PreparedRun",
    "RunOutput",
    "prepare_run",
    "read_run",
    "run_scenario",
    "scenario_sha256",
    "simulate",
]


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


@dataclass
class PreparedRun:
    """A run every check has passed (`prepare_run`): its mission built, its output folder
    free; `run` simulates it and writes the folder."""

    scenario: BaseModel
    mission: Startable
    out_dir: Path
    plots: bool
    animate: bool
    overwrite: bool
    bag: Path | None = None

    @property
    def horizon_s(self) -> float:
        """Simulated seconds the run lasts at most (a mission with an end rule may stop before)."""
        return self.mission.horizon_s

    def run(
        self,
        progress: ProgressCallback | None = None,
        stage: Callable[[str], None] | None = None,
    ) -> RunOutput:
        """Simulate; write metrics.json, trace.npz, scenario.resolved.toml and the plots.
        `stage(what)` is told when the simulation is over and the writing starts."""
        sc, runner = self.scenario, runner_for(self.scenario)
        result = self.mission.run(progress)
        metrics = {"scenario": sc.name, "seed": sc.seed, **runner.metrics(sc, result)}
        digest = scenario_sha256(sc)
        tell = stage or (lambda what: None)
        with staged_folder(
            self.out_dir, kind="run", overwrite=self.overwrite, scenario_sha256=digest
        ) as tmp:
            tell("writing metrics and trace")
            (tmp / "metrics.json").write_text(json.dumps(metrics, indent=2, allow_nan=False) + "\n")
            (tmp / "scenario.resolved.toml").write_text(scenario_to_toml(sc))
            result.save(tmp / "trace.npz")
            if self.plots:
                tell("writing plots")
                runner.plot(sc, result, tmp)
            if self.animate:
                tell("writing mission.gif")
                result.animate(tmp / "mission.gif")
        if self.bag is not None:
            from mascot.run.bag import write_bag

            tell("writing the ROS 2 bag")
            write_bag(self.bag, result)
        return RunOutput(result, metrics, self.out_dir)


def prepare_run(
    scenario: BaseModel,
    out_dir: str | Path,
    *,
    plots: bool | None = None,
    animate: bool | None = None,
    overwrite: bool = False,
    bag: str | Path | None = None,
) -> PreparedRun:
    """Every check of a run before its first simulated step: the options, the mission built
    (`Runner.build`), the output folder, the bag's path (`run.bag`). Plots and animation
    default to the scenario's `output` section."""
    out_dir = Path(out_dir)
    runner = runner_for(scenario)
    want_plots = scenario.output.plots if plots is None else plots
    want_gif = getattr(scenario.output, "animate", False) if animate is None else animate
    if want_gif and not runner.animates:
        raise ConfigError(f"--animate: {scenario.kind} scenarios have no animation")
    if bag is not None:
        from mascot.run.bag import check_bag

        bag = Path(bag)
        check_bag(bag, runner.result)
    mission = runner.build(scenario)
    check_output_folder(out_dir, overwrite=overwrite)
    return PreparedRun(scenario, mission, out_dir, want_plots, want_gif, overwrite, bag)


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
    prepared = prepare_run(scenario, out_dir, plots=plots, animate=animate, overwrite=overwrite)
    return prepared.run(progress)
