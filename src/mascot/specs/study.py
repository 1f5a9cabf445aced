"""What a study of `mascot reproduce` is, as plain data: its runs (a shipped scenario plus
overrides each), the summary of their metrics, and the markdown blocks rendered from it; and
the helpers its summaries share (a seed series' metrics, "mean ± std").

`mascot.run.reproduce` runs a `Reproduction`; a system's `study.py` only states one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Reproduction", "Run", "over_seeds", "seed_runs", "stat"]


@dataclass(frozen=True)
class Run:
    """One mission of a study: a shipped scenario, overrides, and whether to keep its plots."""

    label: str
    scenario: str  # file stem in experiments/
    overrides: tuple[str, ...] = ()
    keep_folder: bool = False  # write the full run folder (trace + plots), not only metrics


@dataclass(frozen=True)
class Reproduction:
    """A study: its runs, the summary of their metrics, and the blocks rendered from it."""

    title: str
    runs: Callable[..., list[Run]]  # runs(quick=bool)
    # summarise(results by label, output folder) -> JSON-able dict; may draw figures there
    summarise: Callable[[dict[str, dict], Path], dict]
    render: Callable[[dict], dict[str, str]]  # block name -> markdown, from the summary alone
    figures: tuple[str, ...] = ()  # PNG files `summarise` writes, linked from report.md
    # With --docs, these files of the study folder are copied to docs/img under these names.
    docs_figures: dict[str, str] = field(default_factory=dict)


def seed_runs(results: dict[str, dict], prefix: str) -> list[dict]:
    """The metrics of every run labelled `<prefix>_seed<k>`, in order of k."""
    labels = sorted((k for k in results if k.rsplit("_seed", 1)[0] == prefix),
                    key=lambda k: int(k.rsplit("seed", 1)[1]))  # fmt: skip
    return [results[k] for k in labels]


def over_seeds(results: dict[str, dict], prefix: str, key: str) -> list:
    """`key` of every run labelled `<prefix>_seed<k>`, in order of k."""
    return [m[key] for m in seed_runs(results, prefix)]


def stat(values: list[float], digits: int = 2) -> str:
    """ "mean ± sample std" of values (just the mean for one value)."""
    a = np.asarray(values, dtype=float)
    mean = f"{a.mean():.{digits}f}"
    return mean if len(a) == 1 else f"{mean} ± {a.std(ddof=1):.{digits}f}"
