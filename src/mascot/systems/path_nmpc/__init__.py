"""Thesis ch. 4: a leader-follower swarm of NMPC agents on a predefined path."""

from __future__ import annotations

from pathlib import Path

from mascot.specs.system import Runner, System
from mascot.swarm.leader_follower.result import LeaderFollowerResult
from mascot.systems.path_nmpc.schema import SwarmPathScenario

__all__ = ["SYSTEM"]


def _build(sc: SwarmPathScenario):
    from mascot.systems.path_nmpc.build import build_swarm_mission

    return build_swarm_mission(sc)


def _metrics(sc: SwarmPathScenario, result) -> dict:
    from mascot.swarm.leader_follower.metrics import leader_follower_metrics

    return leader_follower_metrics(
        result, transient_s=sc.metrics.transient_s, risk_overlap=sc.recovery.enter_overlap
    )


def _plot(sc: SwarmPathScenario, result, folder: Path) -> None:
    from mascot.metrics.coverage import covered_region
    from mascot.systems.path_nmpc.plots import save_swarm_plots

    save_swarm_plots(result, folder, covered=covered_region(result))


def _note(sc: SwarmPathScenario) -> str | None:
    from mascot.swarm.leader_follower.wiring import lossy_channel_note

    return lossy_channel_note(sc)


SYSTEM = System(
    name="path_nmpc",
    chapter="4",
    schema=SwarmPathScenario,
    runner=Runner(
        _build,
        _metrics,
        _plot,
        result=LeaderFollowerResult,
        note=_note,
    ),
    studies={
        "ch4": (
            "mascot.systems.path_nmpc.study:CH4",
            "Tables 4.2, 4.3, leader speed vs eta, safety, loss",
        ),
        "ch4-backends": (
            "mascot.systems.path_nmpc.study:BACKENDS",
            "RTI vs converged NMPC closed loops",
        ),
    },
)
