"""Reduce a sweep's runs to one row per point: mean and sample std of every metric.

A metric is any finite numeric scalar of `metrics.json` (nested tables are flattened to
dotted keys such as `time_in_mode_s.mode_2`; booleans count as 0/1, so the mean of
`mission_complete` is the fraction of missions completed). Lists, strings, nulls and the
run's own `seed` are left out. Each statistic keeps `n`, the number of runs it is over:
a value that is null in some runs (a consensus never reached) is averaged over the others,
and the table says so. Pure Python on purpose: the CLI imports `flatten` without numpy.
"""

from __future__ import annotations

import csv
import io
import math
import statistics
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

__all__ = ["PointStats", "Stat", "aggregate", "csv_text", "flatten", "numeric_scalars"]

_NOT_A_METRIC = {"seed", "scenario_sha256"}


def flatten(metrics: dict, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(dotted key, value) of every leaf of a nested metrics table, in order."""
    for key, value in metrics.items():
        if isinstance(value, dict):
            yield from flatten(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def numeric_scalars(metrics: dict) -> dict[str, float]:
    """The finite numeric scalars of a metrics table, by dotted key."""
    out = {}
    for key, value in flatten(metrics):
        if key in _NOT_A_METRIC or not isinstance(value, int | float):
            continue
        if math.isfinite(value):
            out[key] = float(value)
    return out


@dataclass(frozen=True)
class Stat:
    """Mean and sample standard deviation (ddof = 1) over `n` runs; std is None for n < 2,
    both are None for n = 0."""

    mean: float | None
    std: float | None
    n: int

    @classmethod
    def of(cls, values: list[float]) -> Stat:
        if not values:
            return cls(None, None, 0)
        std = statistics.stdev(values) if len(values) > 1 else None
        return cls(statistics.fmean(values), std, len(values))


@dataclass(frozen=True)
class PointStats:
    """One sweep point: its values of the varied keys, its runs, and their statistics."""

    values: dict[str, Any]  # dotted key -> value of this point
    labels: list[str]  # every run of the point
    failed: list[str]  # the runs of the point that failed
    stats: dict[str, Stat]  # metric -> statistics over the finished runs


def aggregate(
    points: list[tuple[dict[str, Any], list[str]]],
    metrics: dict[str, dict],
    failures: dict[str, str],
    keys: list[str] | None = None,
) -> tuple[list[PointStats], list[str]]:
    """Statistics per point of `keys` (default: every numeric scalar any run has).

    `points` is [(values, run labels)], `metrics` the finished runs' metrics by label.
    Returns the points and the requested keys no finished run has.
    """
    scalars = {label: numeric_scalars(m) for label, m in metrics.items()}
    if keys is None:
        keys = list(dict.fromkeys(k for s in scalars.values() for k in s))
    present = {k for s in scalars.values() for k in s}
    missing = [k for k in keys if k not in present]
    keys = [k for k in keys if k in present]
    rows = []
    for values, labels in points:
        done = [scalars[label] for label in labels if label in scalars]
        stats = {k: Stat.of([s[k] for s in done if k in s]) for k in keys}
        rows.append(PointStats(values, labels, [lb for lb in labels if lb in failures], stats))
    return rows, missing


def csv_text(rows: list[PointStats], varied: list[str]) -> str:
    """summary.csv: one line per point: the varied keys, runs, failed, then <metric>_mean, _std, _n.

    An undefined statistic (std of one run, mean of none) is an empty cell.
    """
    keys = list(rows[0].stats) if rows else []
    header = [*varied, "runs", "failed"]
    header += [f"{k}_{part}" for k in keys for part in ("mean", "std", "n")]

    def cell(v: float | None) -> str:
        return "" if v is None else repr(v)

    text = io.StringIO()
    out = csv.writer(text, lineterminator="\n")
    out.writerow(header)
    for row in rows:
        line = [row.values[k] for k in varied] + [len(row.labels), len(row.failed)]
        for k in keys:
            s = row.stats[k]
            line += [cell(s.mean), cell(s.std), s.n]
        out.writerow(line)
    return text.getvalue()
