"""Performance targets measured by `mascot bench`: one module per chapter, `bench_*.py`.

Each module `bench_*.py` defines `benchmarks(quick: bool) -> list[BenchRow]`. They ship with
the package, so `mascot bench` works from any install, not only from a checkout. Every row is
a ratio of a measurement against a baseline measured in the same run (a real-time budget,
another backend), so the numbers compare across machines better than absolute times.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

__all__ = ["BenchRow", "benchmark_modules", "one_core", "run_benchmarks"]


@dataclass(frozen=True)
class BenchRow:
    name: str
    measured: str  # the measurement, with its unit
    baseline: str  # what it is compared with, with its unit
    ratio: float  # measured / baseline (or baseline / measured for speed-ups: see `name`)
    target: str
    ok: bool


@contextmanager
def one_core() -> Iterator[None]:
    """Pin this process to a single CPU while measuring (Linux; elsewhere a no-op)."""
    if not hasattr(os, "sched_setaffinity"):
        yield
        return
    before = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {min(before)})
    try:
        yield
    finally:
        os.sched_setaffinity(0, before)


def benchmark_modules() -> list[str]:
    """Names of the benchmark modules shipped in `mascot.benchmarks`, sorted."""
    return sorted(
        f"mascot.benchmarks.{m.name}"
        for m in pkgutil.iter_modules(__path__)
        if m.name.startswith("bench_")
    )


def run_benchmarks(
    *, quick: bool = False, console=None, only: list[str] | None = None
) -> list[BenchRow]:
    """Every benchmark module's rows (`only`: the modules named bench_<name> for these)."""
    rows: list[BenchRow] = []
    for name in benchmark_modules():
        if only and name.rsplit(".bench_", 1)[1] not in only:
            continue
        if console is not None:
            console.print(f"running {name.rsplit('.', 1)[1]} ...")
        rows += importlib.import_module(name).benchmarks(quick=quick)
    return rows
