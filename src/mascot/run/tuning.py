"""`mascot tune` and `mascot sensitivity`: the ch. 5 weight tuning and sensitivity analysis
(thesis Sec. 5.7; docs/tuning.md).

`run_tune` minimises Eq. (5.7) over the six shared NMPC weights with Optuna's TPE sampler
(ask and tell: the missions run through the study engine's `execute`, in this process or on
`open_executor`'s processes, and every outcome is told back here). The study lives in an
Optuna storage, by default `study.db` in the output folder, so running the same command again
continues it up to `trials` trials in all. `run_sensitivity` runs one mission per value of one
shared weight through `studies.engine.run_plan` (records, failures, resume as `mascot sweep`).

Library code: nothing here prints; progress goes to a callback.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import tomli_w

from mascot.errors import ConfigError
from mascot.run import engine
from mascot.run.engine import Tally, check_study_folder, open_study_folder, write_atomic
from mascot.run.folders import write_marker
from mascot.run.scenarios import parse_scenario
from mascot.scenarios.loading import apply_overrides, read_toml
from mascot.specs.plan import RunSpec
from mascot.systems.online_planner.schema import OnlineCoverageScenario
from mascot.systems.online_planner.sensitivity import PANELS, panel_values, plot_sensitivity
from mascot.systems.online_planner.tuning import (
    OBJECTIVE,
    SEARCH_SPACE,
    TRIAL_METRICS,
    check_weight,
    objective_terms,
    plot_history,
    shared_values,
    trial_metrics,
    weight_overrides,
)

if TYPE_CHECKING:
    import optuna
    from matplotlib.figure import Figure

__all__ = [
    "OnlineInput",
    "SensitivityResult",
    "TrialTally",
    "TuneResult",
    "load_online_scenario",
    "open_storage",
    "parse_values",
    "run_sensitivity",
    "run_tune",
]

STUDY_DB = "study.db"  # the default storage, in the output folder
_ATTR = "mascot_tune"  # the study's user attribute naming what it was made for
_COUNTED = ("COMPLETE", "FAIL")  # trial states that count towards --trials


@dataclass(frozen=True)
class OnlineInput:
    """A ch. 5 scenario as the commands take it: the file, its table with the --set overrides
    applied (what best.toml is written from) and the validated scenario."""

    path: Path
    overrides: list[str]
    data: dict[str, Any]
    scenario: OnlineCoverageScenario

    def with_sets(self, sets: Sequence[str]) -> OnlineCoverageScenario:
        """The scenario with more --set overrides (validated, not yet checked)."""
        sc = parse_scenario(apply_overrides(self.data, list(sets)), base_dir=self.path.parent)
        assert isinstance(sc, OnlineCoverageScenario)
        return sc


def load_online_scenario(
    path: Path,
    overrides: list[str] | None,
    command: str,
    *,
    centre: Mapping[str, float] | None = None,
) -> OnlineInput:
    """Read, override, validate and check a scenario; ConfigError unless it is a ch. 5
    (online_planner) one. `centre` (shared weight -> value, e.g. `THESIS_OPTIMUM`) sets those
    weights in every cost that has them before the --set overrides, which win."""
    from mascot.run.registry import runner_for

    path = Path(path)
    data = apply_overrides(read_toml(path), list(overrides or []))
    sc = parse_scenario(data, base_dir=path.parent)
    if not isinstance(sc, OnlineCoverageScenario):
        got = getattr(sc, "strategy", None) or sc.kind
        raise ConfigError(f"mascot {command} needs an online_planner scenario (ch. 5), got {got}")
    if centre:
        sets = [*weight_overrides(centre, sc.nmpc.weights), *(overrides or [])]
        return load_online_scenario(path, sets, command)
    runner_for(sc).check(sc)
    return OnlineInput(path, list(overrides or []), data, sc)


def parse_values(text: str, option: str = "--values") -> list[float]:
    """Comma-separated weights, e.g. "0.001,0.005,0.02": each a finite number > 0 (they are
    plotted on a log axis), none twice."""
    items = [item.strip() for item in str(text).split(",")]
    if not any(items):
        raise ConfigError(f"{option}: give the weight's values, comma-separated, e.g. 0.001,0.01")
    values: list[float] = []
    for item in items:
        try:
            value = float(item)
        except ValueError:
            raise ConfigError(f"{option}: {item!r} is not a number") from None
        if not math.isfinite(value) or value <= 0:
            raise ConfigError(
                f"{option}: every value must be a number > 0 (the weight's axis is "
                f"logarithmic), got {item!r}"
            )
        if any(math.isclose(value, v, rel_tol=1e-12) for v in values):
            raise ConfigError(f"{option}: {item!r} is given twice")
        values.append(value)
    return values


def _write_png(fig: Figure, path: Path) -> None:
    """Save a figure through a temporary sibling (never half-written) and free it."""
    from mascot.plots.files import DPI

    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=DPI)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        fig.clear()


def _json(data: object) -> str:
    return json.dumps(data, indent=2, allow_nan=False) + "\n"


# ------------------------------------------------------------------------ mascot tune
def open_storage(url: str) -> optuna.storages.BaseStorage:
    """The Optuna storage at an SQLAlchemy URL (sqlite:///tune.db, postgresql://...), or a
    one-line ConfigError when it cannot be opened."""
    import optuna
    from sqlalchemy.exc import SQLAlchemyError

    try:
        return optuna.storages.RDBStorage(url)
    except (SQLAlchemyError, ImportError, RuntimeError, ValueError) as err:
        why = " ".join(str(err).split("\n")[0].split()) or type(err).__name__
        raise ConfigError(f"--storage {url}: cannot open it as an Optuna storage ({why})") from None


def _shown_url(url: str) -> str:
    """A storage URL without its password."""
    from sqlalchemy.engine import make_url

    try:
        return make_url(url).render_as_string(hide_password=True)
    except Exception:
        return url


def _base_sha256(sc: OnlineCoverageScenario) -> str:
    """Hash of the scenario without its weights: the trials of one study differ only there."""
    data = sc.model_dump(mode="json", exclude_none=True)
    data["nmpc"].pop("weights", None)
    return hashlib.sha256(tomli_w.dumps(data).encode()).hexdigest()


def _made_for(inp: OnlineInput) -> dict[str, Any]:
    """What a study is for: the missions (but their weights), the search space, Eq. (5.7)."""
    return {
        "base_sha256": _base_sha256(inp.scenario),
        "search_space": {k: list(v) for k, v in SEARCH_SPACE.items()},
        "objective": dict(OBJECTIVE),
    }


@dataclass(frozen=True)
class TrialTally:
    """Where a tuning stands: what its progress bar shows."""

    total: int  # trials the study will have
    done: int  # finished or failed trials, resumed ones included
    failed: int
    resumed: int  # trials the study had before this call
    best: float | None  # the lowest J so far
    elapsed_s: float

    @property
    def rate_per_s(self) -> float | None:
        ran = self.done - self.resumed
        return ran / self.elapsed_s if ran and self.elapsed_s > 0 else None

    @property
    def eta_s(self) -> float | None:
        rate = self.rate_per_s
        return (self.total - self.done) / rate if rate else None


@dataclass(frozen=True)
class TuneResult:
    out_dir: Path
    study_name: str
    storage: str  # without a password
    rows: list[dict[str, Any]]  # trials.csv's rows
    best: dict[str, Any] | None  # the best trial's row (None: no trial finished)
    ran: int  # trials run by this call
    resumed: int  # trials the study had before


def _counted(t: optuna.trial.FrozenTrial) -> bool:
    return t.state.name in _COUNTED and not t.user_attrs.get("interrupted")


def _row(t: optuna.trial.FrozenTrial) -> dict[str, Any]:
    attrs = t.user_attrs
    terms = attrs.get("terms") or {}
    metrics = attrs.get("metrics") or {}
    return {
        "trial": t.number,
        "state": t.state.name,
        "J": terms.get("J"),
        **{k: terms.get(k) for k in OBJECTIVE},
        **{k: t.params.get(k) for k in SEARCH_SPACE},
        **{k: metrics.get(k) for k in TRIAL_METRICS},
        "wall_s": attrs.get("wall_s"),
        "error": attrs.get("error"),
    }


def _csv(rows: list[dict[str, Any]]) -> str:
    columns = ["trial", "state", "J", *OBJECTIVE, *SEARCH_SPACE, *TRIAL_METRICS, "wall_s", "error"]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if v is None else v for k, v in row.items()})
    return buf.getvalue()


def _best(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    done = [r for r in rows if r["state"] == "COMPLETE" and r["J"] is not None]
    return min(done, key=lambda r: (r["J"], r["trial"])) if done else None


def _best_toml(inp: OnlineInput, best: dict[str, Any], study: str) -> str:
    params = {k: best[k] for k in SEARCH_SPACE}
    data = apply_overrides(inp.data, weight_overrides(params, inp.scenario.nmpc.weights))
    head = (
        f"# Written by `mascot tune`: {inp.path} with the shared weights of trial "
        f"{best['trial']} of study {study!r}\n# (J = {best['J']:.6g}, Eq. (5.7); "
        "docs/tuning.md). Run it with `mascot run`.\n\n"
    )
    return head + tomli_w.dumps(data)


def _summary(
    inp: OnlineInput, result: TuneResult, trials: int, seed: int, rows: list[dict[str, Any]]
) -> dict[str, Any]:
    best = result.best
    return {
        "scenario": str(inp.path),
        "name": inp.scenario.name,
        "overrides": inp.overrides,
        "study_name": result.study_name,
        "storage": result.storage,
        "seed": seed,
        "objective": {
            "J": "0.05 J_coverage + 0.9 J_detachment + 0.05 J_simlength (Eq. 5.7)",
            "coefficients": OBJECTIVE,
            "J_coverage": "1 - coverage_pct / 100",
            "J_detachment": "detachment_events",
            "J_simlength": "mission_time_s / simulation.max_time_s",
            "max_time_s": inp.scenario.simulation.max_time_s,
        },
        "search_space": {
            k: {"low": lo, "high": hi, "log": True} for k, (lo, hi) in SEARCH_SPACE.items()
        },
        "scenario_weights": shared_values(inp.scenario.nmpc.weights),
        "trials": {
            "requested": trials,
            "in_study": len(rows),
            "complete": sum(r["state"] == "COMPLETE" for r in rows),
            "failed": sum(r["state"] == "FAIL" for r in rows),
            "run_now": result.ran,
            "resumed": result.resumed,
        },
        "best": None
        if best is None
        else {
            "trial": best["trial"],
            "J": best["J"],
            "terms": {k: best[k] for k in OBJECTIVE},
            "params": {k: best[k] for k in SEARCH_SPACE},
            "metrics": {k: best[k] for k in TRIAL_METRICS},
        },
    }


def run_tune(
    inp: OnlineInput,
    out_dir: str | Path,
    *,
    trials: int,
    storage: str | None = None,
    study_name: str | None = None,
    seed: int = 0,
    executor: Executor | None = None,
    jobs: int = 1,
    overwrite: bool = False,
    progress: Callable[[TrialTally], None] | None = None,
) -> TuneResult:
    """Minimise Eq. (5.7) over the shared weights until the study has `trials` finished or
    failed trials; write best.toml, trials.csv, history.png and summary.json to `out_dir`.

    `storage` is an SQLAlchemy URL (default: sqlite in `out_dir/study.db`); the study
    `study_name` (default: the scenario file's stem) is created, or loaded and continued if it
    exists for the same missions. A trial whose mission raises is told to Optuna as failed,
    with its one-line error in trials.csv. Every check runs before the first mission.
    """
    import optuna

    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ConfigError(f"--trials: must be a whole number >= 1 (got {trials!r})")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"--seed: must be a whole number >= 0 (got {seed!r})")
    out_dir = Path(out_dir)
    name = study_name if study_name is not None else inp.path.stem
    if not name.strip():
        raise ConfigError("--study-name: must not be empty")
    check_study_folder(out_dir, "tune", [], overwrite=overwrite)
    made_for = _made_for(inp)
    default = out_dir / STUDY_DB
    url = storage if storage is not None else f"sqlite:///{default.resolve()}"
    # An explicit storage, or the output folder's own from an earlier call, is opened and its
    # study checked before anything is written; a new default one once the folder exists.
    store = open_storage(url) if storage is not None or default.is_file() else None
    study_id = _study_for(store, name, made_for, url) if store is not None else None
    info = {"scenario": str(inp.path), "study_name": name}
    open_study_folder(out_dir, "tune", overwrite=overwrite, **info)
    if store is None:
        store = open_storage(url)
    verbosity = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        old = store.get_all_trials(study_id, deepcopy=False) if study_id is not None else []
        resumed = sum(_counted(t) for t in old)
        # A resumed study continues with fresh draws: the sampler's seed also depends on how
        # many trials the study has (the same seed alone would replay the first session's).
        sampler_seed = int(np.random.SeedSequence([seed, resumed]).generate_state(1)[0])
        sampler = optuna.samplers.TPESampler(seed=sampler_seed, constant_liar=jobs > 1)
        study = optuna.create_study(
            storage=store, study_name=name, direction="minimize", sampler=sampler,
            load_if_exists=True,
        )  # fmt: skip
        if study.user_attrs.get(_ATTR) is None:
            study.set_user_attr(_ATTR, made_for)
        ran = _optimise(inp, study, max(0, trials - resumed), trials, resumed,
                        executor=executor, jobs=jobs, progress=progress, out_dir=out_dir,
                        url=url, seed=seed)  # fmt: skip
        rows = [_row(t) for t in study.get_trials(deepcopy=False)]
    finally:
        optuna.logging.set_verbosity(verbosity)
    result = TuneResult(out_dir, name, _shown_url(url), rows, _best(rows), ran, resumed)
    _write_tune(inp, result, trials, seed, history=True)
    write_marker(out_dir, "tune", **info)
    return result


def _study_for(
    store: optuna.storages.BaseStorage, name: str, made_for: dict[str, Any], url: str
) -> int | None:
    """The id of the study `name` in `store` (None if there is none yet); ConfigError if it
    was made for other missions, another search space or another objective."""
    try:
        study_id = store.get_study_id_from_name(name)
    except KeyError:
        return None
    have = store.get_study_user_attrs(study_id).get(_ATTR)
    if have != made_for:
        what = (
            "was not made by mascot tune"
            if have is None
            else "was made for other missions (the scenario differs in more than its weights), "
            "another search space or another objective"
        )
        raise ConfigError(
            f"--study-name {name}: the study in {_shown_url(url)} {what}; choose another "
            "--study-name or --storage"
        )
    return study_id


def _write_tune(
    inp: OnlineInput, result: TuneResult, trials: int, seed: int, *, history: bool
) -> None:
    out = result.out_dir
    write_atomic(out / "trials.csv", _csv(result.rows))
    write_atomic(out / "summary.json", _json(_summary(inp, result, trials, seed, result.rows)))
    if result.best is not None:
        write_atomic(out / "best.toml", _best_toml(inp, result.best, result.study_name))
    if history:
        title = f"mascot tune {inp.path.stem}: study {result.study_name!r}"
        _write_png(plot_history(result.rows, title=title), out / "history.png")


def _optimise(
    inp: OnlineInput,
    study: optuna.Study,
    n_new: int,
    total: int,
    resumed: int,
    *,
    executor: Executor | None,
    jobs: int,
    progress: Callable[[TrialTally], None] | None,
    out_dir: Path,
    url: str,
    seed: int,
) -> int:
    """Run `n_new` trials (at most `jobs` at once on `executor`); return how many finished."""
    import optuna
    from optuna.distributions import FloatDistribution

    space = {k: FloatDistribution(lo, hi, log=True) for k, (lo, hi) in SEARCH_SPACE.items()}
    weights = inp.scenario.nmpc.weights
    max_time_s = inp.scenario.simulation.max_time_s
    start = time.perf_counter()
    counts = {"done": resumed, "failed": 0, "ran": 0}
    counts["failed"] = sum(
        t.state.name == "FAIL" and _counted(t) for t in study.get_trials(deepcopy=False)
    )
    best = [min((t.value for t in study.get_trials(deepcopy=False)
                 if t.state.name == "COMPLETE" and t.value is not None), default=None)]  # fmt: skip

    def report() -> None:
        if progress is not None:
            progress(TrialTally(total, counts["done"], counts["failed"], resumed, best[0],
                                time.perf_counter() - start))  # fmt: skip

    def spec(trial: optuna.Trial) -> RunSpec | str:
        try:
            sc = inp.with_sets(weight_overrides(trial.params, weights))
            return RunSpec.from_scenario(f"trial{trial.number}", sc)
        except ConfigError as err:
            return engine.one_line(err)

    def tell(trial: optuna.Trial, outcome: dict, wall_s: float) -> None:
        trial.set_user_attr("wall_s", round(wall_s, 3))
        error = outcome.get("error")
        if error is None:
            try:
                terms = objective_terms(outcome["metrics"], max_time_s=max_time_s)
                trial.set_user_attr("metrics", trial_metrics(outcome["metrics"]))
            except (KeyError, ValueError) as err:
                error = engine.one_line(err)
        counts["done"] += 1
        counts["ran"] += 1
        if error is not None:
            trial.set_user_attr("error", error)
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
            counts["failed"] += 1
        else:
            trial.set_user_attr("terms", terms)
            study.tell(trial, terms["J"])
            best[0] = terms["J"] if best[0] is None else min(best[0], terms["J"])
        rows = [_row(t) for t in study.get_trials(deepcopy=False)]
        partial = TuneResult(out_dir, study.study_name, _shown_url(url), rows, _best(rows),
                             counts["ran"], resumed)  # fmt: skip
        _write_tune(inp, partial, total, seed, history=False)
        report()

    running: dict[Future | None, tuple[optuna.Trial, float]] = {}
    asked = 0
    report()
    try:
        while asked < n_new or running:
            while asked < n_new and len(running) < (jobs if executor is not None else 1):
                trial = study.ask(space)
                asked += 1
                job = spec(trial)
                t0 = time.perf_counter()
                if isinstance(job, str):  # the trial's scenario is invalid
                    tell(trial, {"error": job}, 0.0)
                elif executor is None:
                    running[None] = (trial, t0)
                    outcome = _run_mission(job)
                    del running[None]
                    tell(trial, outcome, time.perf_counter() - t0)
                else:
                    running[executor.submit(_run_mission, job)] = (trial, t0)
            if not running:
                continue
            finished, _ = wait([f for f in running if f is not None], return_when=FIRST_COMPLETED)
            for future in finished:
                trial, t0 = running.pop(future)
                try:
                    outcome = future.result()
                except Exception as err:  # the worker died, the result could not come back
                    outcome = {"error": engine.one_line(err)}
                tell(trial, outcome, time.perf_counter() - t0)
    except BaseException:
        for trial, _ in running.values():  # interrupted: close the open trials as failed
            try:
                trial.set_user_attr("interrupted", True)
                trial.set_user_attr("error", "interrupted")
                study.tell(trial, state=optuna.trial.TrialState.FAIL)
            except Exception:
                pass
        raise
    return counts["ran"]


def _run_mission(spec: RunSpec) -> dict:
    """One trial's mission (on a worker): the study engine's `execute`."""
    return engine.execute(spec)


# ------------------------------------------------------------------ mascot sensitivity
@dataclass(frozen=True)
class SensitivityResult:
    out_dir: Path
    rows: list[dict[str, Any]]  # one per value, in the order given
    scenario: dict[str, Any]  # the scenario's own run
    failures: dict[str, str]  # run label -> one-line error


def _plan_sensitivity(
    inp: OnlineInput, weight: str, values: Sequence[float], max_time_s: float
) -> tuple[list[RunSpec], list[float], str]:
    """One spec per value (labels v0, v1, ...) and, unless the scenario's own value is one of
    them, one of the scenario as it is ("scenario"); the scenario's values and its label."""
    from mascot.run.registry import runner_for

    # Both keys of the section: one alone would reset the other to the class default.
    ts = inp.scenario.simulation.ts_s
    cap = [f"simulation.ts_s={ts!r}", f"simulation.max_time_s={float(max_time_s)!r}"]
    weights = inp.scenario.nmpc.weights
    own = shared_values(weights).get(weight, [])
    plan, own_label = [], "scenario"
    for i, value in enumerate(values):
        label = f"v{i}"
        try:
            sc = inp.with_sets([*cap, *weight_overrides({weight: value}, weights)])
            runner_for(sc).check(sc)
        except ConfigError as err:
            raise ConfigError(f"{weight} = {value:g}: {err}") from None
        plan.append(RunSpec.from_scenario(label, sc))
        if len(own) == 1 and math.isclose(own[0], value, rel_tol=1e-9):
            own_label = label
    if own_label == "scenario":
        sc = inp.with_sets(cap)
        runner_for(sc).check(sc)
        plan.append(RunSpec.from_scenario("scenario", sc))
    return plan, own, own_label


def run_sensitivity(
    inp: OnlineInput,
    weight: str,
    values: Sequence[float],
    out_dir: str | Path,
    *,
    max_time_s: float = 800.0,
    executor: Executor | None = None,
    resume: bool = False,
    overwrite: bool = False,
    progress: Callable[[Tally], None] | None = None,
    centre: str = "scenario",
) -> SensitivityResult:
    """Run the scenario once per value of the shared `weight` (the other weights as in the
    scenario, every mission capped at `max_time_s`) and once as it is, unless its own value is
    among `values`; write sensitivity.json and sensitivity.png (Figs. 5.7.1-5.7.4) and the
    runs' records (runs/LABEL/, as `mascot sweep`) to `out_dir`. `centre` names where the
    scenario's weights came from (`"thesis"`: `load_online_scenario(centre=THESIS_OPTIMUM)`)
    for the figure and sensitivity.json."""
    check_weight(weight)
    values = [float(v) for v in values]
    if not values or any(not math.isfinite(v) or v <= 0 for v in values):
        raise ConfigError("--values: every value must be a number > 0")
    if not math.isfinite(max_time_s) or max_time_s <= 0:
        raise ConfigError(f"--max-time: must be a number of seconds > 0 (got {max_time_s!r})")
    out_dir = Path(out_dir)
    plan, own, own_label = _plan_sensitivity(inp, weight, values, max_time_s)
    info = {"scenario": str(inp.path), "weight": weight}
    done = engine.run_plan(plan, out_dir, kind="sensitivity", executor=executor, resume=resume,
                           overwrite=overwrite, progress=progress, **info)  # fmt: skip

    def entry(label: str) -> dict[str, Any]:
        metrics = done.metrics.get(label)
        keys = [k for k, _, _ in PANELS] + ["mission_complete", "detachment_events"]
        shown = panel_values(metrics) if metrics is not None else dict.fromkeys(keys)
        return {"label": label, **shown, "error": done.failures.get(label)}

    rows = [{"value": v, **entry(f"v{i}")} for i, v in enumerate(values)]
    scenario = {"values": own, **entry(own_label)}
    summary = {
        "scenario": str(inp.path),
        "name": inp.scenario.name,
        "overrides": inp.overrides,
        "weight": weight,
        "centre": centre,
        "max_time_s": float(max_time_s),
        "values": values,
        "metrics": {k: dotted for k, dotted, _ in PANELS},
        "rows": rows,
        "scenario_run": scenario,
        "failures": done.failures,
    }
    write_atomic(out_dir / "sensitivity.json", _json(summary))
    others = "at the thesis' Optuna optimum" if centre == "thesis" else "as in the scenario"
    title = f"Sensitivity of {inp.path.stem} to {weight} (others {others})"
    fig = plot_sensitivity(weight, rows, scenario, max_time_s=max_time_s, title=title)
    _write_png(fig, out_dir / "sensitivity.png")
    write_marker(out_dir, "sensitivity", **info)
    return SensitivityResult(out_dir, rows, scenario, done.failures)
