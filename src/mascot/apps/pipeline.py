"""Run a validated scenario end to end and write its output folder.

The folder is checked before the simulation starts and assembled in a hidden sibling that is
renamed into place at the end (`apps.folders`), so a run that fails (bad input found while
wiring, an interrupted simulation) leaves nothing half-written and never deletes a user's file.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel

from mascot.apps.folders import check_output_folder, staged_folder
from mascot.errors import ConfigError
from mascot.scenarios.grid_schema import SwarmGridScenario
from mascot.scenarios.loading import scenario_to_toml
from mascot.scenarios.microgrid_schema import MicrogridScenario
from mascot.scenarios.schema import SwarmPathScenario
from mascot.simulation.grid_results import GridResult
from mascot.simulation.microgrid_results import MicrogridResult
from mascot.simulation.results import SwarmResult

__all__ = [
    "RUNNERS",
    "RunOutput",
    "Runner",
    "read_run",
    "run_scenario",
    "scenario_sha256",
    "simulate",
]

ProgressCallback = Callable[[float, float], None]


@dataclass
class RunOutput:
    """What a run produced: the result container, its metrics, and where they were written."""

    result: object  # SwarmResult, GridResult or MicrogridResult
    metrics: dict
    out_dir: Path | None = None


@dataclass(frozen=True)
class Runner:
    """How one kind of scenario is checked, simulated and plotted."""

    check: Callable[[BaseModel], None]  # every check that needs more than the schema
    simulate: Callable[[BaseModel, ProgressCallback | None], tuple[object, dict]]
    plot: Callable[[BaseModel, object, Path], None]  # PNG plots of (scenario, result) into a folder
    horizon: Callable[[BaseModel], float]  # simulated seconds, for the progress bar
    read: Callable[[Path], object]  # the result container from a run folder's trace.npz
    animate: Callable[[object, Path], None] | None = None  # an animation, if the kind has one
    note: Callable[[BaseModel], str | None] | None = None  # said before the run, if anything


def _swarm_check(sc: SwarmPathScenario) -> None:
    from mascot.scenarios.build import check_geometry

    check_geometry(sc)


def _swarm_simulate(sc: SwarmPathScenario, progress: ProgressCallback | None):
    from mascot.metrics.coverage import swarm_metrics
    from mascot.scenarios.build import build_swarm_mission

    mission = build_swarm_mission(sc)
    result = mission.run(progress)
    metrics = swarm_metrics(result, transient_s=sc.metrics.transient_s)
    return result, metrics


def _swarm_plot(sc: SwarmPathScenario, result, folder: Path) -> None:
    from mascot.metrics.coverage import covered_region
    from mascot.plots.swarm import save_swarm_plots

    save_swarm_plots(result, folder, covered=covered_region(result))


def _swarm_animate(result, folder: Path) -> None:
    from mascot.plots.animation import save_mission_gif

    save_mission_gif(result, folder / "mission.gif")


def _grid_check(sc: SwarmGridScenario) -> None:
    from mascot.scenarios.build_grid import check_grid

    check_grid(sc)


def _grid_simulate(sc: SwarmGridScenario, progress: ProgressCallback | None):
    from mascot.metrics.grid import grid_metrics
    from mascot.scenarios.build_grid import build_grid_mission

    result = build_grid_mission(sc).run(progress)
    metrics = grid_metrics(result, sample_s=sc.metrics.sample_s)
    return result, metrics


def _grid_plot(sc: SwarmGridScenario, result, folder: Path) -> None:
    from mascot.plots.grid import save_grid_plots

    save_grid_plots(result, folder, sample_s=sc.metrics.sample_s)


def _microgrid_check(sc: MicrogridScenario) -> None:
    from mascot.scenarios.build_microgrid import check_microgrid

    check_microgrid(sc)


def _microgrid_simulate(sc: MicrogridScenario, progress: ProgressCallback | None):
    from mascot.metrics.microgrid import microgrid_metrics
    from mascot.scenarios.build_microgrid import run_microgrid

    result = run_microgrid(sc, progress)
    return result, microgrid_metrics(result)


def _microgrid_note(sc: MicrogridScenario) -> str | None:
    """Warn that numba compiles the loop on the first run (no cached machine code yet)."""
    from mascot.simulation import microgrid

    loop = (
        microgrid.simulate_ideal if sc.simulation.plant == "ideal" else microgrid.simulate_converter
    )
    cached = Path(loop.stats.cache_path).glob(f"*.{loop.__name__}-*.nbi")
    if any(cached):
        return None
    return (
        "first run of this microgrid loop: compiling it once with numba (about 10-20 s); "
        "later runs reuse the compiled code"
    )


def _microgrid_plot(sc: MicrogridScenario, result, folder: Path) -> None:
    from mascot.plots.microgrid import save_microgrid_plots

    save_microgrid_plots(result, folder)


RUNNERS: dict[type[BaseModel], Runner] = {
    SwarmPathScenario: Runner(
        _swarm_check,
        _swarm_simulate,
        _swarm_plot,
        lambda sc: sc.simulation.max_time_s,
        read=SwarmResult.read,
        animate=_swarm_animate,
    ),
    SwarmGridScenario: Runner(
        _grid_check,
        _grid_simulate,
        _grid_plot,
        lambda sc: sc.simulation.max_time_s,
        read=GridResult.read,
        animate=_swarm_animate,  # the same top view
    ),
    MicrogridScenario: Runner(
        _microgrid_check,
        _microgrid_simulate,
        _microgrid_plot,
        lambda sc: sc.simulation.duration_s,
        read=MicrogridResult.read,
        note=_microgrid_note,
    ),
}


def runner_for(scenario: BaseModel) -> Runner:
    return RUNNERS[type(scenario)]


def read_run(folder: str | Path) -> tuple[BaseModel, object]:
    """(scenario, result) of a run folder written by `run_scenario`."""
    from mascot.scenarios.loading import load_scenario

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
    if want_gif and runner.animate is None:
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
            runner.animate(output.result, tmp)
    output.out_dir = out_dir
    return output
