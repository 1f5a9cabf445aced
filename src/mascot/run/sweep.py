"""`mascot sweep <file>`: a base scenario, keys to vary, seeds per point; mean and std.

A sweep file (`kind = "sweep"`, `scenarios.sweep_schema`) names a base scenario, a `[vary]`
table (the product of its value lists is the set of points), `seeds` runs per point and
fixed `[set]` overrides. Every run is planned and validated before the first one starts;
the plan then goes through the study engine (`mascot.run.engine`), so a sweep resumes, records
failures, and runs on local processes or a Dask cluster alike.

Every point uses the same child seeds, spawned from `SeedSequence(seed)`: points differ only
in the varied keys (the same bandwidth fields, the same random starts), which is what makes
their difference a paired comparison, as in the thesis' studies over seeds.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from mascot.errors import ConfigError
from mascot.run.aggregate import PointStats, aggregate, csv_text, flatten
from mascot.run.engine import Tally, run_plan, write_atomic
from mascot.run.scenarios import parse_scenario
from mascot.scenarios.files import named_scenarios
from mascot.scenarios.loading import apply_overrides, read_toml, validate
from mascot.scenarios.sweep_schema import SweepFile
from mascot.seeds import child_seeds
from mascot.specs.plan import RunSpec, product_points

__all__ = ["Sweep", "SweepResult", "is_sweep", "load_sweep", "point_name", "run_sweep"]


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: its file, base scenario, points, seeds and the plan of its runs."""

    spec: SweepFile
    base: Path
    points: list[dict[str, Any]]  # dotted key -> value, one dict per point
    seeds: list[int]  # the child seeds every point runs with
    plan: list[RunSpec]  # point-major: the runs of point i are plan[i * K:(i + 1) * K]

    @property
    def keys(self) -> list[str]:
        return list(self.spec.vary)

    def labels(self, point: int) -> list[str]:
        k = len(self.seeds)
        return [s.label for s in self.plan[point * k : (point + 1) * k]]


@dataclass(frozen=True)
class SweepResult:
    """What a sweep produced (also in summary.json and summary.csv)."""

    rows: list[PointStats]
    failures: dict[str, str]  # label -> one-line error
    missing_metrics: list[str]  # requested metrics no finished run has
    reused: int


def is_sweep(path: str | Path) -> bool:
    """Whether a readable TOML file declares `kind = "sweep"` (False if unreadable)."""
    try:
        return read_toml(Path(path)).get("kind") == "sweep"
    except ConfigError:
        return False


def point_name(point: dict[str, Any]) -> str:
    """A point as a person reads it: "path.speed_mps=0.5, swarm.n_agents=3"."""
    return ", ".join(f"{k}={v}" for k, v in point.items()) or "base"


def _base_file(path: Path, base: str) -> Path:
    """`base` relative to the sweep file's folder, else the shipped scenario of that name."""
    candidate = path.parent / base
    if candidate.exists():
        return candidate
    shipped = named_scenarios()
    if base in shipped:
        return shipped[base]
    raise ConfigError(
        f"base: {base!r} is neither a file next to the sweep file nor a shipped scenario "
        "(`mascot list` shows them)"
    )


def _set(data: dict[str, Any], key: str, value: Any, where: str) -> None:
    node = data
    *parents, last = key.split(".")
    for part in parents:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ConfigError(f"{where}: {part!r} is a value, not a table")
    node[last] = value


def load_sweep(path: str | Path, overrides: list[str] | None = None) -> Sweep:
    """Read a sweep file and plan its runs, validating every run's scenario (and the checks
    a run makes before it starts) so that no bad point is found after hours of runs.

    `overrides` (--set) apply to every run, after the file's `[set]`; they may not name a
    varied key.
    """
    from mascot.run.registry import runner_for

    path = Path(path)
    data = read_toml(path, "sweep file")
    if data.get("kind") != "sweep":
        raise ConfigError(f"kind: {str(path)!r} is not a sweep file; run it with mascot run")
    for table in ("vary", "set"):
        if isinstance(data.get(table), dict):
            data[table] = dict(flatten(data[table]))
    spec = validate(SweepFile, data)
    for table, keys in (("vary", spec.vary), ("set", spec.set)):
        if "seed" in keys:
            raise ConfigError(
                f"{table}.seed: a sweep's runs get their seeds from SeedSequence(seed), the "
                "sweep file's `seed` key, with `seeds` runs per point"
            )
    for key in spec.set:
        if key in spec.vary:
            raise ConfigError(f"set.{key}: is also in [vary]; a key is either fixed or varied")
    for item in overrides or []:
        if (key := item.partition("=")[0].strip()) == "seed":
            raise ConfigError("--set seed: a sweep's runs get their seeds from its `seed` key")
        if key in spec.vary:
            raise ConfigError(f"--set {key}: is varied by the sweep ([vary] in {path.name})")
    base = _base_file(path, spec.base)
    data = read_toml(base)
    for key, value in spec.set.items():
        _set(data, key, value, f"set.{key}")
    data = apply_overrides(data, overrides or [])
    seeds = child_seeds(spec.seed, spec.seeds)
    points = product_points(spec.vary)
    plan = []
    for i, point in enumerate(points):
        for k, seed in enumerate(seeds):
            label = f"p{i}_run{k}"
            run = copy.deepcopy(data)
            for key, value in point.items():
                _set(run, key, value, f"vary.{key}")
            run["seed"] = seed
            try:
                sc = parse_scenario(run, base_dir=base.parent)
                runner_for(sc).check(sc)
            except ConfigError as err:
                raise ConfigError(f"point {point_name(point)} (run {label}): {err}") from None
            plan.append(RunSpec.from_scenario(label, sc))
    return Sweep(spec, base, points, seeds, plan)


def _summary(sweep: Sweep, result: SweepResult) -> dict:
    return {
        "name": sweep.spec.name,
        "description": sweep.spec.description,
        "base": str(sweep.base),
        "vary": sweep.keys,
        "seed": sweep.spec.seed,
        "seeds": sweep.seeds,
        "runs": len(sweep.plan),
        "finished": len(sweep.plan) - len(result.failures),
        "reused": result.reused,
        "failures": result.failures,
        "missing_metrics": result.missing_metrics,
        "points": [
            {
                "values": row.values,
                "runs": row.labels,
                "failed": row.failed,
                "metrics": {k: asdict(s) for k, s in row.stats.items()},
            }
            for row in result.rows
        ],
    }


def run_sweep(
    sweep: Sweep,
    out_dir: str | Path,
    *,
    executor: Executor | None = None,
    resume: bool = False,
    overwrite: bool = False,
    progress: Callable[[Tally], None] | None = None,
) -> SweepResult:
    """Run (with `resume`, or reuse) every run of the sweep into `out_dir`; write
    summary.json and summary.csv (mean, std and n per point of each metric) there.

    A failed run is recorded in runs/<label>/error.json and listed in the summary; the
    other runs of its point are still aggregated.
    """
    out_dir = Path(out_dir)
    done = run_plan(sweep.plan, out_dir, kind="sweep", executor=executor, resume=resume,
                    overwrite=overwrite, progress=progress, sweep=sweep.spec.name)  # fmt: skip
    groups = [(point, sweep.labels(i)) for i, point in enumerate(sweep.points)]
    rows, missing = aggregate(groups, done.metrics, done.failures, sweep.spec.metrics)
    result = SweepResult(rows, done.failures, missing, done.reused)
    write_atomic(out_dir / "summary.json", json.dumps(_summary(sweep, result), indent=2) + "\n")
    write_atomic(out_dir / "summary.csv", csv_text(rows, sweep.keys))
    return result
