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

__all__ = [
    "LOSSES",
    "Reproduction",
    "Run",
    "loss_runs",
    "loss_summary",
    "loss_table",
    "over_seeds",
    "seed_runs",
    "stat",
]

# The channel losses every swarm's study flies (`comm.loss`, the same keys in every swarm).
LOSSES = (0.0, 0.1, 0.2, 0.3)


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


def loss_runs(scenario: str, seeds, overrides: tuple[str, ...] = ()) -> list[Run]:
    """A shipped scenario at every loss of `LOSSES`, over `seeds` (labels loss<p>_seed<k>)."""
    return [
        Run(f"loss{p:.1f}_seed{s}", scenario, (*overrides, f"seed={s}", f"comm.loss={p}"))
        for p in LOSSES
        for s in seeds
    ]


def loss_summary(results: dict[str, dict], headline: tuple[str, ...]) -> dict:
    """Per loss of `LOSSES`: each `headline` metric over the seeds, the smallest distance
    between two agents in any run and the safety distance, the missions completed, the copies
    lost, and (where the swarm has one) how many runs the safety filter decided on exact states
    only (its guarantee held)."""
    out = {}
    for p in LOSSES:
        runs = seed_runs(results, f"loss{p:.1f}")
        exact = [m["safety_filter_exact_states"] for m in runs if "safety_filter_exact_states" in m]
        out[f"{p:.1f}"] = {
            "runs": len(runs),
            **{key: [m[key] for m in runs] for key in headline},
            "min_distance_m": min(m["min_distance_m"] for m in runs),
            "safety_distance_m": runs[0]["safety_distance_m"],
            "complete": sum(bool(m["mission_complete"]) for m in runs),
            "messages_lost": [m["messages_lost"]["total"] for m in runs],
            "safety_exact_runs": sum(exact) if exact else None,
        }
    return out


def loss_table(summary: dict, headline: dict[str, tuple[str, int]], title: str) -> str:
    """The markdown table of a `loss_summary`: `headline` maps each metric key to its column
    name and decimals."""
    cols = list(headline.values())
    guarded = any(row["safety_exact_runs"] is not None for row in summary.values())
    head = ["loss", *(name for name, _ in cols), "smallest distance (m)", "complete",
            "copies lost per run"] + (["filter on exact states"] if guarded else [])  # fmt: skip
    lines = [title, "", "| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for p, row in summary.items():
        n = row["runs"]
        cells = [f"{float(p):.0%}"]
        cells += [stat(row[key], digits) for key, (_, digits) in headline.items()]
        cells += [f"{row['min_distance_m']:.2f}", f"{row['complete']}/{n}",
                  f"{np.mean(row['messages_lost']):,.0f}"]  # fmt: skip
        if guarded:
            cells.append(f"{row['safety_exact_runs']}/{n}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
