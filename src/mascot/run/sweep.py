"""`mascot sweep <file>`: a base scenario, keys to vary, seeds per point; mean and std.

A sweep file (`kind = "sweep"`, `scenarios.sweep_schema`) names a base scenario, a `[vary]`
table (the product of its value lists is the set of points), `seeds` runs per point and
fixed `[set]` overrides. Every run is planned and validated before the first one starts;
the plan then goes through the study engine (`mascot.run.engine`), so a sweep resumes, records
failures, and runs on local processes or a Dask cluster alike.

Before the plan is built, the file alone is checked: an empty table or list under `[vary]`
varies nothing and is refused (so are an empty `[set]` table and a value listed twice under
`[vary]`), as is a sweep of more than `MAX_SEEDS` seeds or `MAX_RUNS` runs (counted from the
lengths of the value lists, the product never built). Metric names
cannot be known from the file: a sweep that names `metrics` runs its first run alone (one
per system, if the points span several) and refuses a name its metrics.json does not have
before any other run starts (`check_metrics`).

Every point uses the same child seeds, spawned from `SeedSequence(seed)`: points differ only
in the varied keys (the same bandwidth fields, the same random starts), which is what makes
their difference a paired comparison, as in the thesis' studies over seeds.
"""

from __future__ import annotations

import copy
import difflib
import json
import math
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from mascot.errors import ConfigError
from mascot.run.aggregate import PointStats, aggregate, csv_text, flatten, numeric_scalars
from mascot.run.engine import (
    Tally,
    check_study_folder,
    outcomes,
    run_plan,
    stored_metrics,
    write_atomic,
)
from mascot.run.scenarios import parse_scenario
from mascot.scenarios.files import named_scenarios
from mascot.scenarios.loading import apply_overrides, read_toml, set_keys, validate
from mascot.scenarios.sweep_schema import MAX_RUNS, MAX_SEEDS, SweepFile
from mascot.seeds import child_seeds
from mascot.specs.plan import RunSpec, product_points

__all__ = [
    "Sweep",
    "SweepResult",
    "check_metric_names",
    "check_metrics",
    "is_sweep",
    "load_sweep",
    "point_name",
    "run_sweep",
]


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


def _check_tables(table: Any, where: str) -> None:
    """Refuse an empty table (at any depth) under [vary] or [set], an empty list of values
    under [vary], or a value listed twice there: each would silently run fewer points, or the
    same point twice, than the file reads. A value that is not a table is left to the schema."""
    if not isinstance(table, dict):
        return
    if not table:
        vary = where.startswith("vary")
        does, give = ("varies", "KEY = [values]") if vary else ("sets", "KEY = value")
        alone = ""
        if where == "vary":
            alone = ", or leave [vary] out to run the base scenario alone"
        elif where == "set":
            alone = ", or leave [set] out"
        raise ConfigError(f"{where}: an empty table {does} nothing; give {give}{alone}")
    for key, value in table.items():
        if isinstance(value, dict):
            _check_tables(value, f"{where}.{key}")
        elif where.startswith("vary") and isinstance(value, list):
            dotted = f"{where}.{key}".removeprefix("vary.")
            if not value:
                raise ConfigError(
                    f"vary.{dotted}: an empty list varies nothing; give one value or more, "
                    f"e.g. {dotted} = [a, b] under [vary]"
                )
            seen = [json.dumps(v, sort_keys=True, default=str) for v in value]
            twice = next((v for k, v in enumerate(value) if seen[k] in seen[:k]), None)
            if twice is not None:
                raise ConfigError(
                    f"vary.{dotted}: {twice!r} is listed twice; each point would run twice "
                    "with the same seeds (give more seeds for more runs per point)"
                )


def _check_size(spec: SweepFile) -> None:
    """Refuse more than MAX_SEEDS seeds or MAX_RUNS runs, counted from the lengths of the
    value lists (their product is never built), naming the key that makes the sweep big."""
    if spec.seeds > MAX_SEEDS:
        raise ConfigError(
            f"seeds: {spec.seeds:,} runs per point is more than the cap of {MAX_SEEDS:,}; "
            f"give 1 to {MAX_SEEDS:,} (docs/scenarios.md, Sweep files)"
        )
    counts = {f"vary.{key}": len(values) for key, values in spec.vary.items()}
    points = math.prod(counts.values())  # 1 when nothing varies
    runs = points * spec.seeds
    if runs <= MAX_RUNS:
        return
    driver, most = max([*counts.items(), ("seeds", spec.seeds)], key=lambda item: item[1])
    size = " x ".join(f"{n:,}" for n in counts.values())
    size = f"{size} = {points:,} points" if len(counts) > 1 else f"{points:,} points"
    unit = "seeds" if driver == "seeds" else "values"
    raise ConfigError(
        f"{driver}: {size} x {spec.seeds:,} seeds = {runs:,} runs, more than the cap of "
        f"{MAX_RUNS:,} runs per sweep; {driver} is its largest factor ({most:,} {unit}): give "
        "fewer values or seeds, or split the study into several sweep files"
    )


def _check_metric_list(names: list[str] | None) -> None:
    """What the file alone tells of `metrics`: no name twice, no key that is not a metric."""
    for k, name in enumerate(names or []):
        if name in names[:k]:
            raise ConfigError(f"metrics: {name!r} is listed twice")
        if not numeric_scalars({name: 0.0}):  # what the aggregator leaves out whatever it holds
            raise ConfigError(
                f"metrics: {name!r} is recorded beside the metrics, not one of them "
                "(summary.json lists the runs' seeds)"
            )


def load_sweep(path: str | Path, overrides: list[str] | None = None) -> Sweep:
    """Read a sweep file and plan its runs, validating every run's scenario (and the checks
    a run makes before it starts) so that no bad point is found after hours of runs.

    `overrides` (--set) apply to every run, after the file's `[set]`; they may not name a
    varied key. Empty `[vary]` tables and lists, and a sweep bigger than the caps, are
    refused before anything is planned; metric names are checked by `check_metrics`.
    """
    from mascot.run.registry import runner_for

    path = Path(path)
    data = read_toml(path, "sweep file")
    if data.get("kind") != "sweep":
        raise ConfigError(f"kind: {str(path)!r} is not a sweep file; run it with mascot run")
    for table in ("vary", "set"):
        if table in data:
            _check_tables(data[table], table)
    for table in ("vary", "set"):
        if isinstance(data.get(table), dict):
            data[table] = dict(flatten(data[table]))
    spec = validate(SweepFile, data)
    _check_size(spec)
    _check_metric_list(spec.metrics)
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
                sc = parse_scenario(run, base_dir=base.parent, set_keys=set_keys(overrides))
                runner_for(sc).check(sc)
            except ConfigError as err:
                raise ConfigError(f"point {point_name(point)} (run {label}): {err}") from None
            what = ", ".join([*(f"{k}={v}" for k, v in point.items()), f"seed={seed}"])
            plan.append(RunSpec.from_scenario(label, sc, what=what))
    return Sweep(spec, base, points, seeds, plan)


def _is_number(value: Any) -> bool:
    """Whether a metrics.json value can be averaged (None: a null, a number in other runs)."""
    return value is None or isinstance(value, bool | int | float)


def _metric_problem(name: str, leaves: dict[str, Any], runs: str) -> str | None:
    """What is wrong with the metric `name` given the leaves (dotted key -> value) of the
    metrics.json of `runs`, or None if the sweep can aggregate it."""
    if name in leaves:
        value = leaves[name]
        if _is_number(value):
            return None
        what = "a list" if isinstance(value, list) else f"a {type(value).__name__}"
        return f"is {what} in metrics.json, not a number a sweep can average"
    parts = name.split(".")
    for k in range(1, len(parts)):
        head = ".".join(parts[:k])
        if head in leaves and leaves[head] is None:
            return None  # a table that is null in these runs (no rendezvous) may be one in others
    inner = [key for key, v in leaves.items() if key.startswith(f"{name}.") and _is_number(v)]
    if inner:
        return f"is a table; give one of its numbers: {', '.join(inner)}"
    allowed = [key for key, v in leaves.items() if _is_number(v) and numeric_scalars({key: 0.0})]
    close = difflib.get_close_matches(name, allowed, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"is not in the metrics.json of run {runs}{hint}; allowed: {', '.join(allowed)}"


def check_metric_names(names: list[str], metrics: dict[str, dict]) -> None:
    """Refuse a metric name that no run of `metrics` (label -> metrics.json) can give a number
    for: unknown, a list or a string, or a table (then its numeric keys are named). A name
    under a table that is null in these runs is let through: it may be one in other runs.
    """
    leaves: dict[str, Any] = {}
    for record in metrics.values():
        for key, value in flatten(record):
            if leaves.get(key) is None:
                leaves[key] = value
    runs = ", ".join(metrics)
    for name in names:
        if (problem := _metric_problem(name, leaves, runs)) is not None:
            raise ConfigError(f"metrics: {name!r} {problem}")


def check_metrics(
    sweep: Sweep,
    out_dir: str | Path | None = None,
    *,
    executor: Executor | None = None,
    resume: bool = False,
) -> dict[str, dict]:
    """Check the sweep's `metrics` names against the metrics.json of one run of each system
    in the plan (one in all, but for a sweep that varies `strategy`), before the others run.

    With `resume`, a run stored in the sweep folder `out_dir` serves; otherwise the first run
    of the system runs now (through `executor`; in this process without one), nothing
    written. Returns the outcomes of the runs it ran (label -> `execute`'s outcome), which
    `run_plan` then records instead of running them again. Raises ConfigError naming an
    unknown name. If one of those runs fails, nothing is checked: a failed run tells no names
    (its error is in its outcome, and the sweep's end warns of a metric no run had).
    """
    if sweep.spec.metrics is None:
        return {}
    stored = stored_metrics(Path(out_dir), "sweep", sweep.plan) if resume and out_dir else {}
    systems: dict[tuple[Any, Any], list[RunSpec]] = {}
    for spec in sweep.plan:
        system = (spec.scenario.get("kind"), spec.scenario.get("strategy"))
        systems.setdefault(system, []).append(spec)
    known, probes = {}, []
    for specs in systems.values():
        label = next((s.label for s in specs if s.label in stored), None)
        if label is not None:
            known[label] = stored[label]
        else:
            probes.append(specs[0])
    ran = {spec.label: outcome for spec, outcome in outcomes(probes, executor)}
    if all("metrics" in outcome for outcome in ran.values()):
        known.update({label: outcome["metrics"] for label, outcome in ran.items()})
        check_metric_names(sweep.spec.metrics, known)
    return ran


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

    A failed run is recorded in runs/<label>/error.json (its error names the run's varied
    keys and values) and listed in the summary; the other runs of its point are still
    aggregated. Named `metrics` are checked first (`check_metrics`): an unknown one is a
    ConfigError after one run, and nothing is written.
    """
    out_dir = Path(out_dir)
    check_study_folder(out_dir, "sweep", sweep.plan, overwrite=overwrite)
    if progress is not None:
        progress(Tally(len(sweep.plan)))
    ran = check_metrics(sweep, out_dir, executor=executor, resume=resume)
    done = run_plan(sweep.plan, out_dir, kind="sweep", executor=executor, resume=resume,
                    overwrite=overwrite, progress=progress, ran=ran,
                    sweep=sweep.spec.name)  # fmt: skip
    groups = [(point, sweep.labels(i)) for i, point in enumerate(sweep.points)]
    rows, missing = aggregate(groups, done.metrics, done.failures, sweep.spec.metrics)
    result = SweepResult(rows, done.failures, missing, done.reused)
    write_atomic(out_dir / "summary.json", json.dumps(_summary(sweep, result), indent=2) + "\n")
    write_atomic(out_dir / "summary.csv", csv_text(rows, sweep.keys))
    return result
