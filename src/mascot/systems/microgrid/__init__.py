"""Thesis ch. 8: state-of-charge consensus of backup batteries in an islanded DC microgrid."""

from __future__ import annotations

from pathlib import Path

from mascot.specs.system import Runner, System
from mascot.systems.microgrid.result import MicrogridResult
from mascot.systems.microgrid.schema import MicrogridScenario

__all__ = ["SYSTEM"]


def _build(sc: MicrogridScenario):
    from mascot.systems.microgrid.build import build_microgrid

    return build_microgrid(sc)


def _metrics(sc: MicrogridScenario, result) -> dict:
    from mascot.systems.microgrid.metrics import microgrid_metrics

    return microgrid_metrics(result)


def _note(sc: MicrogridScenario) -> str | None:
    """Warn that numba compiles the loop on the first run (no cached machine code yet)."""
    from mascot.systems.microgrid import loops

    loop = loops.simulate_ideal if sc.simulation.plant == "ideal" else loops.simulate_converter
    cached = Path(loop.stats.cache_path).glob(f"*.{loop.__name__}-*.nbi")
    if any(cached):
        return None
    return (
        "first run of this microgrid loop: compiling it once with numba (about 10-20 s); "
        "later runs reuse the compiled code"
    )


def _plot(sc: MicrogridScenario, result, folder: Path) -> None:
    from mascot.systems.microgrid.plots import save_microgrid_plots

    save_microgrid_plots(result, folder)


SYSTEM = System(
    name="microgrid",
    chapter="8",
    schema=MicrogridScenario,
    runner=Runner(
        _build,
        _metrics,
        _plot,
        result=MicrogridResult,
        note=_note,
    ),
    studies={
        "ch8": ("mascot.systems.microgrid.study:CH8", "Examples 1-3, sensors, bus-voltage loop")
    },
)
