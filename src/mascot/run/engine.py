"""Run a plan into a study folder: one record per run, failures isolated, resumable.

Layout of a study folder (`.mascot-run` marker of the study's kind):

    runs/<label>/scenario.resolved.toml   the run's resolved scenario (rebuilds it)
    runs/<label>/metrics.json             its metrics and `scenario_sha256`, when it finished
    runs/<label>/error.json               the one-line error, when it failed
    <label>/                              the full run folder of a spec with `keep_folder`

Workers only compute: `execute(spec)` rebuilds the scenario from the spec's data, simulates
it and returns the metrics (and, for a kept folder, the folder's files as bytes). Everything
is written here, in the calling process, so local processes and a Dask cluster on other
machines behave the same and a worker never needs the study folder. A run that raises is
recorded and the study goes on; the caller decides what a study with failures means. A
spec's `what` (the varied keys and values of a sweep's run) is named in its error line.

Library code: nothing here prints; progress goes to a callback.
"""

from __future__ import annotations

import itertools
import json
import os
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor, Future, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import tomli_w

from mascot.errors import ConfigError
from mascot.run.folders import check_output_folder, is_mascot_folder, staged_folder
from mascot.specs.plan import RunSpec

__all__ = [
    "PlanResult",
    "Tally",
    "check_study_folder",
    "execute",
    "failure_line",
    "one_line",
    "open_study_folder",
    "outcomes",
    "run_plan",
    "stored_metrics",
    "write_atomic",
]

METRICS, ERROR, RESOLVED = "metrics.json", "error.json", "scenario.resolved.toml"


@dataclass(frozen=True)
class Tally:
    """Where a plan stands: what a progress bar shows."""

    total: int
    done: int = 0  # finished or failed, reused included
    failed: int = 0
    reused: int = 0  # finished before (resumed), not run again
    elapsed_s: float = 0.0

    @property
    def rate_per_s(self) -> float | None:
        """Runs per second executed here (reused runs excluded), None before the first."""
        ran = self.done - self.reused
        return ran / self.elapsed_s if ran and self.elapsed_s > 0 else None

    @property
    def eta_s(self) -> float | None:
        """Seconds until the last run at the rate so far, None while it is unknown."""
        rate = self.rate_per_s
        return (self.total - self.done) / rate if rate else None


@dataclass
class PlanResult:
    """What a plan produced: the metrics of every finished run (in plan order), the one-line
    error of every failed one, and how many were reused from an earlier call."""

    metrics: dict[str, dict] = field(default_factory=dict)
    failures: dict[str, str] = field(default_factory=dict)
    reused: int = 0


def write_atomic(path: Path, text: str) -> None:
    """Write `text` to `path` through a temporary sibling, so it is never half-written."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def one_line(err: BaseException) -> str:
    """An exception as one line: a ConfigError's message as it is (it names the key), any
    other with its type, since "division by zero" alone does not say what went wrong."""
    text = " ".join(str(err).split())
    if isinstance(err, ConfigError):
        return text
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


def failure_line(spec: RunSpec, error: str) -> str:
    """The error of a failed run as recorded: with the spec's `what`, which run it was
    ("run p1_run0 failed: sensors.bits=12, seed=1234: RuntimeError: ..."), else as it is."""
    return f"run {spec.label} failed: {spec.what}: {error}" if spec.what else error


# ------------------------------------------------------------------- on the worker
def execute(spec: RunSpec) -> dict:
    """Run one spec; return {"metrics": ..., "files": {path: bytes}} or {"error": line}.

    What a worker does, locally or on a cluster: it needs the package, not the study folder
    or the scenario files. Any exception becomes the error record (the study goes on); an
    interruption is not caught.
    """
    from mascot.run.folders import MARKER
    from mascot.run.pipeline import run_scenario, simulate
    from mascot.run.scenarios import parse_scenario

    try:
        with tempfile.TemporaryDirectory(prefix="mascot-run-") as tmp:
            scenario = parse_scenario(spec.scenario_in(Path(tmp)))
            if not spec.keep_folder:
                return {"metrics": simulate(scenario).metrics, "files": {}}
            folder = Path(tmp) / "run"
            output = run_scenario(scenario, folder)
            # The marker and the resolved scenario are written by the study (the resolved
            # scenario from the spec, so it names the study machine's data files).
            files = {
                p.relative_to(folder).as_posix(): p.read_bytes()
                for p in sorted(folder.rglob("*"))
                if p.is_file() and p.name not in (MARKER, RESOLVED)
            }
            return {"metrics": output.metrics, "files": files}
    except Exception as err:
        return {"error": one_line(err)}


# ------------------------------------------------------------------- in the study
def _check_labels(plan: list[RunSpec]) -> None:
    seen: set[str] = set()
    for spec in plan:
        name = spec.label
        if not name or name in (".", "..", "runs") or "/" in name or "\\" in name:
            raise ValueError(f"run label {name!r} cannot name a folder")
        if name in seen:
            raise ValueError(f"run label {name!r} appears twice in the plan")
        seen.add(name)


def check_study_folder(out_dir: Path, kind: str, plan: list[RunSpec], *, overwrite: bool) -> None:
    """Before any work, refuse a study folder (or a kept run folder in it) that mascot may
    not write: a study folder of `kind` is continued in place, anything else must be new,
    empty or a mascot folder (or `overwrite`), as for `mascot run`."""
    _check_labels(plan)
    if is_mascot_folder(out_dir, kind):
        check_output_folder(out_dir, overwrite=True)  # protected paths, files, writability
    else:
        check_output_folder(out_dir, overwrite=overwrite)
    for spec in plan:
        if spec.keep_folder:
            check_output_folder(out_dir / spec.label, overwrite=overwrite)


def open_study_folder(out_dir: Path, kind: str, *, overwrite: bool, **info: object) -> None:
    """Make `out_dir` a study folder of `kind`: kept as it is when it already is one (its runs
    are resumed or rerun in place), else created, or replaced as `mascot run` replaces a
    folder (staged, so nothing of the user's is lost without `overwrite`)."""
    if not is_mascot_folder(out_dir, kind):
        with staged_folder(out_dir, kind=kind, overwrite=overwrite, **info):
            pass


def _stored(out_dir: Path) -> dict[str, tuple[str, dict]]:
    """scenario hash -> (label, metrics) of every run stored in the study folder."""
    found: dict[str, tuple[str, dict]] = {}
    for path in sorted((out_dir / "runs").glob(f"*/{METRICS}")):
        try:
            record = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(record, dict) and isinstance(sha := record.pop("scenario_sha256", None), str):
            found.setdefault(sha, (path.parent.name, record))
    return found


def _reuse(out_dir: Path, plan: list[RunSpec], *, overwrite: bool) -> dict[str, dict]:
    """Metrics of the specs of `plan` that finished before from the same inputs, found by
    hash: a run stored under another label (a point that moved in the product) is reused
    too, and its record copied to the new label. A kept run folder must be in place."""
    stored = _stored(out_dir)
    reused = {}
    for spec in plan:
        if (hit := stored.get(spec.sha256)) is None:
            continue
        label, metrics = hit
        if spec.keep_folder and not (
            label == spec.label and is_mascot_folder(out_dir / spec.label, "run")
        ):
            continue
        if label != spec.label:
            _record(out_dir, spec, {"metrics": metrics, "files": {}}, overwrite=overwrite)
        reused[spec.label] = metrics
    return reused


def stored_metrics(out_dir: Path, kind: str, plan: list[RunSpec]) -> dict[str, dict]:
    """Metrics of the specs of `plan` stored (under any label) in the study folder `out_dir` of
    `kind` from the same inputs, by the spec's label; nothing is written."""
    if not is_mascot_folder(Path(out_dir), kind):
        return {}
    stored = _stored(Path(out_dir))
    return {s.label: stored[s.sha256][1] for s in plan if s.sha256 in stored}


def _record(out_dir: Path, spec: RunSpec, outcome: dict, *, overwrite: bool) -> str | None:
    """Write the outcome of one run; return its error line, or None if it finished."""
    folder = out_dir / "runs" / spec.label
    folder.mkdir(parents=True, exist_ok=True)
    resolved = tomli_w.dumps(spec.scenario)
    write_atomic(folder / RESOLVED, resolved)
    error = outcome.get("error")
    if error is None:
        try:
            if spec.keep_folder:
                digest = spec.sha256
                with staged_folder(out_dir / spec.label, kind="run", overwrite=overwrite,
                                   scenario_sha256=digest) as tmp:  # fmt: skip
                    for name, blob in outcome["files"].items():
                        (tmp / name).parent.mkdir(parents=True, exist_ok=True)
                        (tmp / name).write_bytes(blob)
                    (tmp / RESOLVED).write_text(resolved)
            record = {**outcome["metrics"], "scenario_sha256": spec.sha256}
            text = json.dumps(record, indent=2, allow_nan=False) + "\n"
        except (ConfigError, OSError, ValueError) as err:  # e.g. a NaN metric, a full disk
            error = one_line(err)
        else:
            write_atomic(folder / METRICS, text)  # last: the record a resume trusts
            (folder / ERROR).unlink(missing_ok=True)
            return None
    (folder / METRICS).unlink(missing_ok=True)  # no stale numbers beside the error
    error = failure_line(spec, error)
    record = {"label": spec.label, "error": error, "scenario_sha256": spec.sha256}
    write_atomic(folder / ERROR, json.dumps(record, indent=2) + "\n")
    return error


def outcomes(specs: list[RunSpec], executor: Executor | None) -> Iterator[tuple[RunSpec, dict]]:
    """(spec, outcome) as runs finish: in order in this process without an executor (easy to
    debug, warnings reach the caller), else in order of completion."""
    if executor is None:
        for spec in specs:
            yield spec, execute(spec)
        return
    futures: dict[Future, RunSpec] = {executor.submit(execute, spec): spec for spec in specs}
    for future in as_completed(futures):
        try:
            outcome = future.result()
        except Exception as err:  # the worker died, the result could not be sent back, ...
            outcome = {"error": one_line(err)}
        yield futures[future], outcome


def run_plan(
    plan: Iterable[RunSpec],
    out_dir: Path,
    *,
    kind: str,
    executor: Executor | None = None,
    resume: bool = True,
    overwrite: bool = False,
    progress: Callable[[Tally], None] | None = None,
    ran: dict[str, dict] | None = None,
    **info: object,
) -> PlanResult:
    """Run every spec of `plan` (or reuse it) into the study folder `out_dir` of `kind`.

    `executor` is any `concurrent.futures.Executor` (a process pool, a Dask cluster's
    `get_executor()`); None runs in this process. With `resume`, a run whose metrics are
    stored from the same inputs (`RunSpec.sha256`, under any label) is not run again; failed
    runs always are. `ran` holds outcomes of `execute` computed before, by label (a sweep's
    first run, run alone to check its metric names): they are recorded, not run again.
    `info` goes into a new folder's marker. Progress is reported after every run.
    """
    plan = list(plan)
    out_dir = Path(out_dir)
    check_study_folder(out_dir, kind, plan, overwrite=overwrite)
    open_study_folder(out_dir, kind, overwrite=overwrite, **info)
    stored = _reuse(out_dir, plan, overwrite=overwrite) if resume else {}
    result = PlanResult(reused=len(stored))
    finished: dict[str, dict] = dict(stored)
    start = time.perf_counter()

    def report() -> None:
        if progress is not None:
            done = len(finished) + len(result.failures)
            progress(Tally(len(plan), done, len(result.failures), result.reused,
                           time.perf_counter() - start))  # fmt: skip

    report()
    ran = {label: outcome for label, outcome in (ran or {}).items() if label not in stored}
    todo = [s for s in plan if s.label not in stored]
    before = ((s, ran[s.label]) for s in todo if s.label in ran)
    rest = outcomes([s for s in todo if s.label not in ran], executor)
    for spec, outcome in itertools.chain(before, rest):
        error = _record(out_dir, spec, outcome, overwrite=overwrite)
        if error is None:
            finished[spec.label] = outcome["metrics"]
        else:
            result.failures[spec.label] = error
        report()
    result.metrics = {s.label: finished[s.label] for s in plan if s.label in finished}
    result.failures = {s.label: result.failures[s.label] for s in plan
                       if s.label in result.failures}  # fmt: skip
    return result
