"""Thesis ch. 6: event-triggered distributed MPC of a leader-follower quadrotor swarm."""

from __future__ import annotations

from pathlib import Path

from mascot.specs.system import ProgressCallback, Runner, System
from mascot.systems.et_dmpc.result import EtDmpcResult
from mascot.systems.et_dmpc.schema import EtDmpcScenario

__all__ = ["SYSTEM"]


def _check(sc: EtDmpcScenario) -> None:
    from mascot.systems.et_dmpc.build import check_scenario

    check_scenario(sc)


def _simulate(sc: EtDmpcScenario, progress: ProgressCallback | None):
    from mascot.systems.et_dmpc.build import build_mission
    from mascot.systems.et_dmpc.metrics import et_dmpc_metrics

    result = build_mission(sc).run(progress)
    return result, et_dmpc_metrics(result)


def _plot(sc: EtDmpcScenario, result, folder: Path) -> None:
    from mascot.systems.et_dmpc.plots import save_et_dmpc_plots

    save_et_dmpc_plots(result, folder)


def _horizon(sc: EtDmpcScenario) -> float:
    from mascot.systems.et_dmpc.build import mission_steps

    return mission_steps(sc) * sc.simulation.ts_s


SYSTEM = System(
    name="et_dmpc",
    chapter="6",
    schema=EtDmpcScenario,
    runner=Runner(_check, _simulate, _plot, _horizon, result=EtDmpcResult),
    studies={
        "ch6": (
            "mascot.systems.et_dmpc.study:CH6",
            "Figs. 6.6.3-6.6.9, Tables 6.3, 6.4; loss, delay, N up to 64",
        ),
    },
)
