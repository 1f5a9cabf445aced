"""Thesis ch. 6: event-triggered distributed MPC of a leader-follower quadrotor swarm."""

from __future__ import annotations

from pathlib import Path

from mascot.specs.system import Runner, System
from mascot.systems.et_dmpc.result import EtDmpcResult
from mascot.systems.et_dmpc.schema import EtDmpcScenario

__all__ = ["SYSTEM"]


def _build(sc: EtDmpcScenario):
    from mascot.systems.et_dmpc.build import build_mission

    return build_mission(sc)


def _metrics(sc: EtDmpcScenario, result) -> dict:
    from mascot.systems.et_dmpc.metrics import et_dmpc_metrics

    return et_dmpc_metrics(result)


def _plot(sc: EtDmpcScenario, result, folder: Path) -> None:
    from mascot.systems.et_dmpc.plots import save_et_dmpc_plots

    save_et_dmpc_plots(result, folder)


SYSTEM = System(
    name="et_dmpc",
    chapter="6",
    schema=EtDmpcScenario,
    runner=Runner(_build, _metrics, _plot, result=EtDmpcResult),
    studies={
        "ch6": (
            "mascot.systems.et_dmpc.study:CH6",
            "Figs. 6.6.3-6.6.9, Tables 6.3, 6.4; loss, delay, N up to 64",
        ),
        "faults": (
            "mascot.systems.et_dmpc.fault_study:FAULTS",
            "experiment A on a lossy, delayed network: RMSE, rho, d_min against the loss",
        ),
        "quadrotor": (
            "mascot.systems.et_dmpc.plant_study:QUADROTOR",
            "the swarms on the quadrotor plant beside their own model; the loop's step response",
        ),
    },
)
