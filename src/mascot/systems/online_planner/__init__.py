"""Thesis ch. 5: a leader-follower swarm whose leader plans its path online to cover a convex
target area."""

from __future__ import annotations

from pathlib import Path

from mascot.specs.system import Runner, System
from mascot.systems.online_planner.result import CoverageResult
from mascot.systems.online_planner.schema import OnlineCoverageScenario

__all__ = ["SYSTEM"]


def _build(sc: OnlineCoverageScenario):
    from mascot.systems.online_planner.build import build_coverage_mission

    return build_coverage_mission(sc)


def _metrics(sc: OnlineCoverageScenario, result) -> dict:
    from mascot.systems.online_planner.metrics import coverage_metrics

    return coverage_metrics(
        result,
        transient_s=sc.metrics.transient_s,
        risk_overlap=sc.recovery.enter_overlap,
        cell_m=sc.planner.cell_m,
        image_width_px=sc.camera.image_width_px,
    )


def _plot(sc: OnlineCoverageScenario, result, folder: Path) -> None:
    from mascot.systems.online_planner.plots import save_coverage_plots

    save_coverage_plots(
        result,
        folder,
        cell_m=sc.planner.cell_m,
        z_bounds=(sc.altitude.z_min_m, sc.altitude.z_max_m),
        l_thr_pct=sc.planner.l_thr_pct,
        h_thr_pct=sc.planner.h_thr_pct,
    )


def _note(sc: OnlineCoverageScenario) -> str | None:
    from mascot.swarm.leader_follower.wiring import lossy_channel_note

    return lossy_channel_note(sc)


SYSTEM = System(
    name="online_planner",
    chapter="5",
    schema=OnlineCoverageScenario,
    runner=Runner(
        _build,
        _metrics,
        _plot,
        result=CoverageResult,
        note=_note,
    ),
    studies={
        "ch5": (
            "mascot.systems.online_planner.study:CH5",
            "Figs. 5.4.4, 5.6.1-5.6.5, 5.7.1-5.7.4: coverage vs N, shapes, profiles, baseline",
        ),
    },
)
