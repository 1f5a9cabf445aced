"""`mascot bench`: run the benchmark scripts in benchmarks/ and collect their rows.

Each script defines `benchmarks(quick: bool) -> list[BenchRow]`. Every row is a ratio of a
measurement against a baseline measured in the same run (a real-time budget, another backend),
so the numbers compare across machines better than absolute times.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from mascot.errors import ConfigError

__all__ = ["BENCHMARKS_DIR", "BenchRow", "one_core", "run_benchmarks"]

BENCHMARKS_DIR = Path(__file__).resolve().parents[3] / "benchmarks"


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


def run_benchmarks(
    *, quick: bool = False, console=None, directory: Path = BENCHMARKS_DIR
) -> list[BenchRow]:
    scripts = sorted(directory.glob("bench_*.py"))
    if not scripts:
        raise ConfigError(f"benchmarks: no bench_*.py in {directory} (run from a mascot checkout)")
    rows: list[BenchRow] = []
    for script in scripts:
        if console is not None:
            console.print(f"running {script.name} ...")
        spec = importlib.util.spec_from_file_location(script.stem, script)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        rows += module.benchmarks(quick=quick)
    return rows
