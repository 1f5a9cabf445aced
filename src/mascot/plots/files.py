"""Writing figures to a run folder, the same way for every kind of result."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

from matplotlib.figure import Figure

__all__ = ["DPI", "save_figures"]

DPI = 130


def save_figures(builders: Mapping[str, Callable[[], Figure]], out_dir: str | Path) -> list[Path]:
    """Build each figure, save it as `out_dir / name` and free it; return the paths written.

    Figures are built one at a time so a long list never holds them all in memory.
    """
    out = Path(out_dir)
    paths = []
    for name, build in builders.items():
        fig = build()
        fig.savefig(out / name, dpi=DPI)
        fig.clear()
        paths.append(out / name)
    return paths
