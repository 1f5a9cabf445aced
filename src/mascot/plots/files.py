"""What every plot module shares: the palette and writing figures to a run folder."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

from matplotlib.figure import Figure

__all__ = ["DPI", "TAB10", "save_figures"]

DPI = 130
# matplotlib's tab10 cycle by name: the first colour marks the leader / battery 1.
TAB10 = (
    "tab:blue",
    "tab:orange",
    "tab:green",
    "tab:red",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
    "tab:gray",
)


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
