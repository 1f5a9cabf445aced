"""The `mascot` command line: a thin shell over library calls.

Every subcommand returns an exit code: 0 on success, 2 on bad input (one line on stderr, no
traceback, nothing written), 1 when a check it runs fails or runs of a study or sweep failed
(the others are written and the failures listed), 130 / 143 when interrupted by
SIGINT / SIGTERM (one line, `interrupted`, and no staging folder left behind).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import signal
import sys
import warnings
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich import box
from rich.console import Console, Group
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table
from rich.text import Text

from mascot.errors import ConfigError
from mascot.run.aggregate import flatten
from mascot.run.registry import STUDIES

if TYPE_CHECKING:
    from mascot.run.engine import Tally
    from mascot.run.sweep import Sweep, SweepResult
    from mascot.run.tuning import TrialTally

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain help: rich markup would swallow text in brackets
    help="mascot: Multi-Agent Systems COntrol Toolkit (thesis reproductions and studies).",
)
console = Console(stderr=True)
out = Console()

SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set", help="Override a scenario key, e.g. --set swarm.n_agents=6 (repeatable)."
    ),
]
QuietOption = Annotated[
    bool, typer.Option("--quiet", "-q", help="No progress bar or summary, only the results path.")
]
RunOutOption = Annotated[
    Path | None,
    typer.Option("--out", help="Output folder (default: out/NAME, NAME the scenario's)."),
]
NoPlotsOption = Annotated[bool, typer.Option("--no-plots", help="Skip the PNG plots.")]
OverwriteOption = Annotated[
    bool,
    typer.Option(
        "--overwrite",
        help="Replace the output folder even if it holds files mascot did not write "
        "(never the current directory, its parents, the home directory or /).",
    ),
]
JobsOption = Annotated[
    int, typer.Option("--jobs", "-j", min=1, help="Parallel processes (--engine local).")
]
EngineOption = Annotated[
    str,
    typer.Option(
        "--engine",
        help="Where the runs execute: local (processes of this machine) or dask (a Dask "
        "cluster at --address; needs mascot[dask]).",
    ),
]
AddressOption = Annotated[
    str | None,
    typer.Option("--address", help="The Dask scheduler, tcp://HOST:PORT (--engine dask)."),
]
ScenarioArgument = Annotated[
    str, typer.Argument(help="Scenario TOML file, or the name of a shipped one (`mascot list`).")
]


class Interrupted(BaseException):
    """SIGINT or SIGTERM: unwinds like KeyboardInterrupt (so staging folders are removed)."""

    def __init__(self, code: int) -> None:
        super().__init__(code)
        self.code = code


_received: list[int] = []  # signals received, in case C code swallowed the exception


def _interrupt(signum: int, _frame) -> None:
    _received.append(signum)
    raise Interrupted(128 + signum)


def _interrupted(err: BaseException | None) -> bool:
    """Whether `err` is, or was caused by, an interruption (C extensions such as numpy's
    __array__ protocol wrap an exception raised inside them in a SystemError)."""
    while err is not None:
        if isinstance(err, Interrupted | KeyboardInterrupt):
            return True
        err = err.__cause__ or err.__context__
    return False


def _fail(message: str) -> typer.Exit:
    console.print(f"[bold red]error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    return typer.Exit(code=2)


def _warn(messages: list[warnings.WarningMessage]) -> None:
    for w in dict.fromkeys(str(m.message) for m in messages):
        console.print(f"[yellow]warning:[/] {escape(w)}", highlight=False, soft_wrap=True)


class Bar:
    """A live progress bar: `bar(done, total)` moves it (the total may change: a mission that
    ends early), `bar.stage(what)` says what it does once the counting is over."""

    def __init__(self, bar: Progress, task) -> None:
        self._bar, self._task = bar, task
        self.done: float = 0.0
        self.total: float | None = None

    def __call__(self, done: float, total: float, info: str | None = None) -> None:
        self.done, self.total = done, total
        text = f"{done:.0f}/{total:.0f}" if info is None else info
        self._bar.update(self._task, completed=done, total=total, info=text)

    def stage(self, what: str) -> None:
        self._bar.update(self._task, completed=self.total, info=f"{what} ...")


@contextmanager
def progress_bar(description: str, total: float | None, *, quiet: bool) -> Iterator[Bar | None]:
    """Yield a `Bar` (None if quiet); `total` None until the first update tells it."""
    if quiet:
        yield None
        return
    columns = [
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
    ]
    with Progress(*columns, console=console, transient=True) as bar:
        yield Bar(bar, bar.add_task(escape(description), total=total, info=""))


def _clock(seconds: float) -> str:
    minutes, s = divmod(round(seconds), 60)
    return f"{minutes // 60}:{minutes % 60:02d}:{s:02d}"


def tally_text(t: Tally) -> str:
    """A study's progress in words: runs done, failed, reused, rate and ETA."""
    parts = [f"{t.done}/{t.total} runs"]
    if t.failed:
        parts.append(f"{t.failed} failed")
    if t.reused:
        parts.append(f"{t.reused} reused")
    if (rate := t.rate_per_s) is not None:
        parts.append(f"{rate:.2g} runs/s" if rate >= 1 else f"{60 * rate:.2g} runs/min")
    if (eta := t.eta_s) is not None:
        parts.append(f"ETA {_clock(eta)}")
    return ", ".join(parts)


@contextmanager
def study_progress(description: str, total: int, *, quiet: bool) -> Iterator:
    """Yield a callback `update(tally)` for the study engine (None if quiet)."""
    with progress_bar(description, total, quiet=quiet) as update:
        yield None if update is None else (lambda t: update(t.done, t.total, escape(tally_text(t))))


# ------------------------------------------------------------------------- the summary
_UNITS = {  # key suffix -> unit (metrics.json names carry their unit, docs/scenarios.md)
    "m2": "m²",
    "mps": "m/s",
    "m": "m",
    "s": "s",
    "ms": "ms",
    "a": "A",
    "v": "V",
    "wh": "Wh",
    "ah": "Ah",
    "deg": "deg",
    "kbps": "kbit/s",
}


def unit_of(key: str) -> str:
    """The unit of a (flattened, dotted) metrics key, from the last part that names one."""
    for part in reversed(key.split(".")):
        words = part.split("_")
        if len(words) > 1 and words[-1] in _UNITS:
            return _UNITS[words[-1]]
        if "ms" in words[1:-1]:  # solve_ms_median
            return "ms"
        if words[0] == "bytes":  # bytes_sent
            return "B"
    return ""


SHOWN_ITEMS = 20  # a longer list (a per-agent list of 20 agents is the longest) is a series
# A float this small against its key's scale is round-off (a charge balance of 8.6e-14 Ah, a
# residual of 1e-16 A): it is shown as 0, metrics.json keeps the exact value.
ROUND_OFF = 1e-9


def _numbers(value: object) -> Iterator[float]:
    if isinstance(value, float | int) and not isinstance(value, bool):
        yield abs(float(value))
    elif isinstance(value, list):
        for item in value:
            yield from _numbers(item)


def unit_scales(rows: Iterable[tuple[str, object]]) -> dict[str, float]:
    """The scale of each unit among (key, value) rows: the largest magnitude its keys take,
    and at least 1 (of the unit), so a lone round-off value is still one."""
    scales: dict[str, float] = {}
    for key, value in rows:
        unit = unit_of(key)
        finite = [x for x in _numbers(value) if math.isfinite(x)]
        scales[unit] = max([scales.get(unit, 1.0), *finite])
    return scales


def shown(value: object, scale: float = 1.0) -> str:
    """A metric value as a person reads it: fixed point with 4 significant digits where that
    is readable, scientific notation otherwise, "-" for a missing value, 0 for round-off
    (below ROUND_OFF of `scale`, the key's scale: `unit_scales`)."""
    if value is None:
        return "-"
    if isinstance(value, bool) or isinstance(value, int | str):
        return str(value)
    if isinstance(value, float):
        if abs(value) < ROUND_OFF * scale:
            return "0"
        rounded = float(f"{value:.4g}")  # 0.99999 is shown as 1.000, not 1.0000
        if rounded == 0 or not math.isfinite(rounded):
            return f"{rounded:g}"
        magnitude = math.floor(math.log10(abs(rounded)))
        if magnitude >= 6 or magnitude < -3:
            return f"{rounded:.3e}"
        if magnitude >= 3:
            return f"{value:.0f}"  # every integer digit
        return f"{rounded:.{3 - magnitude}f}"
    if isinstance(value, list):
        if len(value) > SHOWN_ITEMS:  # a time series: its length and ends, the rest on file
            return (f"{len(value)} values, {shown(value[0])} ... {shown(value[-1])} "
                    "(metrics.json)")  # fmt: skip
        return "[" + ", ".join(shown(v, scale) for v in value) + "]"
    return str(value)


def shown_rows(rows: list[tuple[str, object]]) -> list[str]:
    """`shown` of each (key, value), round-off judged against the scale of the key's unit
    among these rows."""
    scales = unit_scales(rows)
    return [shown(value, scales[unit_of(key)]) for key, value in rows]


def summary_table(metrics: dict) -> Table:
    """metrics.json as a table: full key names (never cut), units, readable numbers."""
    rows = list(flatten(metrics))
    table = Table(show_header=True, header_style="bold")
    table.add_column("metric", no_wrap=True, min_width=max(len(k) for k, _ in rows))
    table.add_column("value", justify="right", overflow="fold")
    table.add_column("unit")
    for (key, _), text in zip(rows, shown_rows(rows), strict=True):
        table.add_row(key, text, unit_of(key))
    return table


# ------------------------------------------------------------------------- commands
def _scenario_path(name: str) -> Path:
    from mascot.scenarios.files import find_scenario

    return find_scenario(name)


@app.command()
def run(
    scenario: ScenarioArgument,
    out_dir: RunOutOption = None,
    overrides: SetOption = None,
    animate: Annotated[bool, typer.Option("--animate", help="Also write mission.gif.")] = False,
    no_plots: NoPlotsOption = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print metrics.json to stdout.")] = False,
    overwrite: OverwriteOption = False,
    quiet: QuietOption = False,
    bag: Annotated[
        Path | None,
        typer.Option(
            "--bag",
            help="Also record the run as a ROS 2 bag (rosbag2, MCAP) at this new path "
            "(the extra mascot[ros]).",
        ),
    ] = None,
) -> None:
    """Run a scenario and write metrics.json, trace.npz, scenario.resolved.toml and plots."""
    from mascot.run.pipeline import prepare_run
    from mascot.run.registry import runner_for
    from mascot.run.scenarios import load_scenario

    try:
        path = _scenario_path(scenario)
        sc = load_scenario(path, overrides)
        target = out_dir or Path("out") / path.stem
        prepared = prepare_run(
            sc, target, plots=False if no_plots else None, animate=animate or None,
            overwrite=overwrite, bag=bag,
        )  # fmt: skip
        runner = runner_for(sc)
        note = runner.note(sc) if runner.note else None
        if note and not quiet:
            console.print(f"note: {escape(note)}", highlight=False, soft_wrap=True)
        with progress_bar(sc.name, prepared.horizon_s, quiet=quiet) as bar:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                result = prepared.run(bar, bar and bar.stage)
    except ConfigError as err:
        raise _fail(str(err)) from None
    if bar is not None and bar.total is not None and bar.total < prepared.horizon_s * (1 - 1e-9):
        console.print(
            f"the mission finished at t = {bar.total:.1f} s, before the "
            f"{prepared.horizon_s:.1f} s it was allowed", highlight=False, soft_wrap=True,
        )  # fmt: skip
    _warn(caught)
    if as_json:
        out.print_json(json.dumps(result.metrics))
        return
    if not quiet:
        out.print(summary_table(result.metrics))
    out.print(f"results in {escape(str(result.out_dir))}", highlight=False, soft_wrap=True)


@app.command()
def launch(
    scenario: ScenarioArgument,
    out_dir: RunOutOption = None,
    overrides: SetOption = None,
    port: Annotated[
        int | None,
        typer.Option(
            "--port", min=1, max=65535, help="Loopback port to listen on (default: a free one)."
        ),
    ] = None,
    no_plots: NoPlotsOption = False,
    overwrite: OverwriteOption = False,
    quiet: QuietOption = False,
    clock: Annotated[
        str,
        typer.Option(
            "--clock", help="lockstep (as fast as it goes) or realtime (the scenario's rate)."
        ),
    ] = "lockstep",
) -> None:
    """Run a swarm scenario as a world process and one process per agent over Zenoh
    (lockstep: the same run folder as `mascot run`; the extra mascot[zenoh])."""
    from mascot.run.launch import Launch

    try:
        path = _scenario_path(scenario)
        target = out_dir or Path("out") / path.stem
        run = Launch(path, overrides or [], target, port=port, overwrite=overwrite,
                     plots=False if no_plots else None, clock=clock)  # fmt: skip
        if not quiet:
            console.print(f"{run.n_agents} agent processes over Zenoh at {run.endpoint}",
                          highlight=False)  # fmt: skip
        with progress_bar(path.stem, run.horizon_s, quiet=quiet) as bar:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                result = run.run(bar, bar and bar.stage)
    except ConfigError as err:
        raise _fail(str(err)) from None
    _warn(caught)
    if not quiet:
        out.print(summary_table(result.metrics))
    calls = sum(len(v) for p in run.proxies for v in p.call_s.values())
    wire = sum(p.bytes_sent + p.bytes_received for p in run.proxies)
    out.print(
        f"over Zenoh: {calls:,} agent calls, {wire / 1e6:.2f} MB of calls and answers "
        "(the agents' own messages inside them are bytes_sent)", highlight=False, soft_wrap=True,
    )  # fmt: skip
    if run.clock is not None:
        c = run.clock
        out.print(
            f"realtime: {c.misses} of {c.steps} steps missed their {1e3 * c.ts:.0f} ms "
            f"deadline (longest step {1e3 * c.worst_s:.0f} ms)", highlight=False, soft_wrap=True,
        )  # fmt: skip
    out.print(f"results in {escape(str(result.out_dir))}", highlight=False, soft_wrap=True)


@app.command()
def agent(
    index: Annotated[int, typer.Option("--id", help="The agent's index (0: the leader).")],
    scenario: Annotated[str, typer.Option("--scenario", help="The scenario the world runs.")],
    connect: Annotated[str, typer.Option("--connect", help="The world's endpoint, tcp/HOST:PORT.")],
    swarm: Annotated[
        str | None, typer.Option("--swarm", help="The swarm's key name (default: the scenario's).")
    ] = None,
    overrides: SetOption = None,
) -> None:
    """Serve one agent of a launched swarm (started by `mascot launch`, or by hand)."""
    from mascot.run.launch import serve, swarm_name

    try:
        path = _scenario_path(scenario)
        serve(path, overrides or [], index, connect, swarm or swarm_name(path.stem))
    except ConfigError as err:
        raise _fail(str(err)) from None


@app.command()
def validate(
    scenario: Annotated[
        str, typer.Argument(help="Scenario, comparison or sweep file, or a shipped name.")
    ],
    overrides: SetOption = None,
) -> None:
    """Check a scenario, comparison or sweep file (and overrides) without running it; a sweep
    that names `metrics` runs its first run, the only way to know the keys it produces."""
    from mascot.run.compare import is_comparison, load_comparison
    from mascot.run.engine import failure_line
    from mascot.run.registry import runner_for
    from mascot.run.scenarios import load_scenario
    from mascot.run.sweep import check_metrics, is_sweep, load_sweep

    failed: list[str] = []  # the run a sweep's metric names were checked on, if it failed
    try:
        path = _scenario_path(scenario)
        if is_comparison(path):
            spec = load_comparison(path, overrides)
            scenarios = [sc for _, sc in spec.scenarios]
            what = spec.spec.description
        elif is_sweep(path):
            sweep = load_sweep(path, overrides)  # every run's scenario, checked
            with warnings.catch_warnings():  # the run's own warnings are not the file's
                warnings.simplefilter("ignore")
                ran = check_metrics(sweep)  # the metric names, against the first run's metrics
            specs = {s.label: s for s in sweep.plan}
            failed = [failure_line(specs[k], o["error"]) for k, o in ran.items() if "error" in o]
            scenarios = []
            what = (
                f"{sweep.spec.description or 'sweep'}; {len(sweep.points)} points x "
                f"{len(sweep.seeds)} seeds = {len(sweep.plan)} runs"
            )
            if ran:
                what += f"; metrics checked on run {', '.join(ran)}"
        else:
            scenarios = [load_scenario(path, overrides)]
            what = scenarios[0].description or scenarios[0].kind
        for sc in scenarios:
            runner_for(sc).check(sc)
    except ConfigError as err:
        raise _fail(str(err)) from None
    for line in failed:
        console.print(f"[bold red]error:[/] {escape(line)} (so the metric names are unchecked)",
                      highlight=False, soft_wrap=True)  # fmt: skip
    if failed:
        raise typer.Exit(code=1)
    out.print(f"{escape(str(path))}: valid ({escape(what)})", highlight=False, soft_wrap=True)


@app.command(name="list")
def list_scenarios() -> None:
    """List the scenarios shipped with mascot: `mascot run NAME` runs one."""
    from mascot.scenarios.files import named_scenarios
    from mascot.scenarios.loading import read_toml

    table = Table("name", "kind", "description", show_lines=False)
    for name, path in named_scenarios().items():
        data = read_toml(path)
        kind = data.get("strategy", data.get("kind", ""))
        table.add_row(name, kind, data.get("description", ""))
    table.columns[0].no_wrap = True
    out.print(table)


@app.command()
def reproduce(
    study: Annotated[
        str, typer.Argument(help=f"Which study: {', '.join(STUDIES)}.", show_default=False)
    ],
    out_dir: Annotated[
        Path | None,
        typer.Option("--out", help="Output folder (default: out/reproduce_STUDY)."),
    ] = None,
    quick: Annotated[bool, typer.Option("--quick", help="Fewer seeds (see each study).")] = False,
    jobs: JobsOption = 2,
    engine: EngineOption = "local",
    address: AddressOption = None,
    fresh: Annotated[
        bool, typer.Option("--fresh", help="Rerun every run (stored runs are otherwise reused).")
    ] = False,
    docs: Annotated[
        Path | None,
        typer.Option(
            "--docs",
            help="Also write the study's summary to DOCS/studies/STUDY.json and its tables "
            "into the marked blocks of DOCS/*.md and DOCS/../README.md.",
        ),
    ] = None,
    overwrite: OverwriteOption = False,
    quiet: QuietOption = False,
    overrides: SetOption = None,
) -> None:
    """Reproduce a thesis study's tables and figures beside the thesis' numbers (report.md).

    --set applies to every run of the study (e.g. plant.kind=quadrotor); such a study is not
    the published one, so --docs refuses it.

    A run whose metrics are stored for the same resolved scenario is reused (an interrupted
    study resumes); after changing the code, use --fresh. A failed run does not stop the
    others; the report then lists the failures (exit 1) and a rerun retries only them."""
    from mascot.run.registry import load_study
    from mascot.run.reproduce import StudyIncomplete, reproduce_study

    if study not in STUDIES:
        raise _fail(f"study: {study!r} has no reproduction; allowed: {', '.join(STUDIES)}")
    if overrides and docs is not None:
        raise _fail("--docs: publishes the study as shipped; rerun without --set")
    target = out_dir or Path("out") / f"reproduce_{study}"
    try:
        plan = load_study(study)
        runs = [
            dataclasses.replace(r, overrides=(*r.overrides, *(overrides or ())))
            for r in plan.runs(quick=quick)
        ]
        with study_progress(f"reproduce {study}", len(runs), quiet=quiet) as update:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                report = reproduce_study(
                    study,
                    runs,
                    target,
                    jobs=jobs,
                    fresh=fresh,
                    docs=docs,
                    overwrite=overwrite,
                    progress=update,
                    engine=engine,
                    address=address,
                )
    except ConfigError as err:
        raise _fail(str(err)) from None
    except StudyIncomplete as err:
        _warn(caught)
        if not quiet:
            typer.echo(err.report.read_text())
        console.print(f"[bold red]error:[/] {escape(str(err))}", highlight=False, soft_wrap=True)
        raise typer.Exit(code=1) from None
    _warn(caught)
    if not quiet:
        typer.echo(report.read_text())
    out.print(f"report in {escape(str(report))}", highlight=False, soft_wrap=True)


NARROWEST = 80  # columns: the terminal the tables are made to fit


def sweep_table(sweep: Sweep, result: SweepResult) -> Group:
    """Mean and std of every metric at every point: a heading, then one table per metric (its
    name the title), a row per point. Split by metric, a table's width does not grow with the
    metric names, so at 80 columns numbers and units stay whole; the runs a mean is over get
    a column only when some point lost runs (else the heading says every one finished)."""
    metrics = list(result.rows[0].stats) if result.rows else []
    scales = unit_scales([(m, row.stats[m].mean) for m in metrics for row in result.rows])
    lost = any(row.stats[m].n != len(row.labels) for m in metrics for row in result.rows)
    names = sweep.keys or ["point"]
    points = [[shown(row.values[k]) for k in sweep.keys] or ["base"] for row in result.rows]
    widths = [max(len(p[i]) for p in points) for i in range(len(names))]
    numbers = 4 * 10  # mean, std, n, unit: "-1.234e+05" at most
    if sum(map(max, widths, map(len, names))) + numbers + 2 * len(names) + 10 <= NARROWEST:
        headers = names
    else:  # a key longer than its values wraps at its dots
        headers = [
            k if len(k) <= w else k.replace(".", ".\n") for k, w in zip(names, widths, strict=True)
        ]
    heading = f"{sweep.spec.name}: {len(sweep.seeds)} runs per point"
    parts: list = [Text(heading if lost else f"{heading}, every one finished", style="bold")]
    for key in metrics:
        unit = unit_of(key)
        table = Table(title=escape(key), title_justify="left", show_header=True,
                      header_style="bold", box=box.SIMPLE_HEAD, collapse_padding=True)  # fmt: skip
        for header in headers:
            table.add_column(escape(header), justify="right", no_wrap=True)
        for name in ("mean", "std", *(["n"] if lost else []), "unit"):
            table.add_column(name, justify="left" if name == "unit" else "right", no_wrap=True)
        for row, values in zip(result.rows, points, strict=True):
            s = row.stats[key]
            n = [f"{s.n}/{len(row.labels)}"] if lost else []
            table.add_row(*(escape(v) for v in values), shown(s.mean, scales[unit]),
                          shown(s.std, scales[unit]), *n, unit)  # fmt: skip
        parts.append(table)
    return Group(*parts)


@app.command()
def sweep(
    file: Annotated[str, typer.Argument(help="Sweep file (kind = sweep), or a shipped name.")],
    out_dir: Annotated[
        Path | None,
        typer.Option("--out", help="Output folder (default: out/NAME, NAME the file's)."),
    ] = None,
    overrides: SetOption = None,
    jobs: JobsOption = 2,
    engine: EngineOption = "local",
    address: AddressOption = None,
    resume: Annotated[
        bool,
        typer.Option("--resume", help="Skip runs stored in --out for the same resolved scenario."),
    ] = False,
    overwrite: OverwriteOption = False,
    quiet: QuietOption = False,
) -> None:
    """Run a base scenario over the product of the varied keys, several seeds per point;
    write runs/LABEL/metrics.json, summary.json and summary.csv (mean, std per point).

    A failed run does not stop the others: it is listed (exit 1) and --resume retries it."""
    from mascot.run.engine import check_study_folder
    from mascot.run.executors import open_executor
    from mascot.run.sweep import load_sweep, run_sweep

    try:
        with open_executor(engine, jobs=jobs, address=address) as executor:
            path = _scenario_path(file)
            plan = load_sweep(path, overrides)
            target = out_dir or Path("out") / path.stem
            check_study_folder(target, "sweep", plan.plan, overwrite=overwrite)
            with study_progress(plan.spec.name, len(plan.plan), quiet=quiet) as update:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    result = run_sweep(plan, target, executor=executor, resume=resume,
                                       overwrite=overwrite, progress=update)  # fmt: skip
    except ConfigError as err:
        raise _fail(str(err)) from None
    _warn(caught)
    if result.missing_metrics:
        missing = ", ".join(result.missing_metrics)
        console.print(f"[yellow]warning:[/] metrics: no finished run has {escape(missing)}",
                      highlight=False, soft_wrap=True)  # fmt: skip
    if not quiet and any(row.stats for row in result.rows):
        out.print(sweep_table(plan, result))
    for error in result.failures.values():  # "run LABEL failed: its keys and values: error"
        console.print(f"[bold red]{escape(error)}[/]", highlight=False, soft_wrap=True)
    out.print(f"results in {escape(str(target))}", highlight=False, soft_wrap=True)
    if result.failures:
        console.print(f"[bold red]error:[/] {len(result.failures)} of {len(plan.plan)} runs "
                      "failed; --resume reruns only them", highlight=False)  # fmt: skip
        raise typer.Exit(code=1)


@app.command()
def compare(
    comparison: Annotated[
        str, typer.Argument(help="Comparison file (kind = comparison), or a shipped name.")
    ],
    out_dir: Annotated[
        Path | None,
        typer.Option("--out", help="Output folder (default: out/NAME, NAME the file's)."),
    ] = None,
    overrides: SetOption = None,
    overwrite: OverwriteOption = False,
    quiet: QuietOption = False,
) -> None:
    """Run several strategies on the same path and bandwidth; compare area and circularity."""
    from mascot.run.compare import load_comparison, run_comparison

    try:
        path = _scenario_path(comparison)
        spec = load_comparison(path, overrides)
        target = out_dir or Path("out") / path.stem
        with contextlib.ExitStack() as stack:

            def bar(label: str):
                stack.close()  # one live progress bar at a time: finish the previous run's
                return stack.enter_context(progress_bar(label, None, quiet=quiet))

            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                table = run_comparison(spec, target, progress=bar, overwrite=overwrite)
    except ConfigError as err:
        raise _fail(str(err)) from None
    _warn(caught)
    if not quiet:
        view = Table(show_header=True, header_style="bold")
        view.add_column("metric", no_wrap=True)
        for label in table:
            view.add_column(escape(label), justify="right")
        view.add_column("unit")
        for key in spec.headline_keys:
            view.add_row(key, *(shown(table[label][key]) for label in table), unit_of(key))
        out.print(view)
    out.print(f"results in {escape(str(target))}", highlight=False, soft_wrap=True)


def tune_text(t: TrialTally) -> str:
    """A tuning's progress in words: trials done, failed, resumed, the best J, rate and ETA."""
    parts = [f"{t.done}/{t.total} trials"]
    if t.failed:
        parts.append(f"{t.failed} failed")
    if t.resumed:
        parts.append(f"{t.resumed} resumed")
    if t.best is not None:
        parts.append(f"best J {t.best:.4g}")
    if (rate := t.rate_per_s) is not None:
        parts.append(f"{60 * rate:.2g} trials/min")
    if (eta := t.eta_s) is not None:
        parts.append(f"ETA {_clock(eta)}")
    return ", ".join(parts)


@app.command()
def tune(
    scenario: Annotated[
        str, typer.Argument(help="A ch. 5 scenario (strategy = online_planner), or a shipped name.")
    ],
    trials: Annotated[
        int,
        typer.Option("--trials", help="Trials the study should have in all (resumed ones count)."),
    ] = 50,
    storage: Annotated[
        str | None,
        typer.Option(
            "--storage",
            help="Optuna storage, an SQLAlchemy URL such as sqlite:///tune.db (default: "
            "study.db in the output folder); an existing study of that name is continued.",
        ),
    ] = None,
    study_name: Annotated[
        str | None,
        typer.Option("--study-name", help="The study's name (default: the scenario file's stem)."),
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the TPE sampler.")] = 0,
    jobs: Annotated[
        int, typer.Option("--jobs", "-j", min=1, help="Trials run at once (local processes).")
    ] = 1,
    out_dir: Annotated[
        Path | None,
        typer.Option("--out", help="Output folder (default: out/tune-NAME, NAME the file's)."),
    ] = None,
    overrides: SetOption = None,
    overwrite: OverwriteOption = False,
    quiet: QuietOption = False,
) -> None:
    """Tune the shared NMPC weights of an online_planner scenario with Optuna (Eq. 5.7):
    write best.toml (the scenario with the best weights), trials.csv, history.png, summary.json.

    Running it again with the same output folder (or --storage and --study-name) continues
    the study up to --trials trials. A trial whose mission fails is recorded as failed."""
    from mascot.run.executors import open_executor
    from mascot.run.tuning import load_online_scenario, run_tune
    from mascot.systems.online_planner.tuning import OBJECTIVE, SEARCH_SPACE

    try:
        if trials < 1:
            raise ConfigError(f"--trials: must be >= 1 (got {trials})")
        path = _scenario_path(scenario)
        inp = load_online_scenario(path, overrides, "tune")
        target = out_dir or Path("out") / f"tune-{path.stem}"
        with open_executor("local", jobs=jobs) as executor:
            with progress_bar(f"tune {path.stem}", trials, quiet=quiet) as update:
                report = (
                    None
                    if update is None
                    else (lambda t: update(t.done, t.total, escape(tune_text(t))))
                )
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    result = run_tune(inp, target, trials=trials, storage=storage,
                                      study_name=study_name, seed=seed, executor=executor,
                                      jobs=jobs, overwrite=overwrite, progress=report)  # fmt: skip
    except ConfigError as err:
        raise _fail(str(err)) from None
    _warn(caught)
    failed = [r for r in result.rows if r["state"] == "FAIL"]
    best = result.best
    if not quiet and best is not None:
        table = Table(title=escape(f"best of {len(result.rows)} trials: trial {best['trial']}"),
                      show_header=True, header_style="bold")  # fmt: skip
        table.add_column("", no_wrap=True)
        table.add_column("value", justify="right")
        table.add_column("unit")
        keys = ["J", *OBJECTIVE, *SEARCH_SPACE, "coverage_pct", "mission_time_s",
                "detachment_events", "control_effort", "path_length_m.total"]  # fmt: skip
        rows = [(key, best[key]) for key in keys]
        for key, value in rows:
            table.add_row(key, shown(value), unit_of(key))
        out.print(table)
    for row in failed[-5:]:
        console.print(f"[yellow]failed trial:[/] {row['trial']}: {escape(str(row['error']))}",
                      highlight=False, soft_wrap=True)  # fmt: skip
    if failed:
        console.print(f"[yellow]warning:[/] {len(failed)} of {len(result.rows)} trials failed "
                      "(trials.csv lists each one's error)", highlight=False)  # fmt: skip
    out.print(f"results in {escape(str(result.out_dir))}", highlight=False, soft_wrap=True)
    if best is None:
        console.print("[bold red]error:[/] no trial finished, so there is no best.toml",
                      highlight=False)  # fmt: skip
        raise typer.Exit(code=1)


@app.command()
def sensitivity(
    scenario: Annotated[
        str, typer.Argument(help="A ch. 5 scenario (strategy = online_planner), or a shipped name.")
    ],
    weight: Annotated[
        str,
        typer.Option("--weight", help="The shared weight to vary: w_p, w_l, w_f, w_z, w_u, w_du."),
    ],
    values: Annotated[
        str, typer.Option("--values", help="Its values, comma-separated, e.g. 0.001,0.005,0.02.")
    ],
    max_time: Annotated[
        float, typer.Option("--max-time", help="Every mission stops after this many seconds.")
    ] = 800.0,
    centre: Annotated[
        str,
        typer.Option(
            "--centre",
            help="The other weights: 'thesis' (the Optuna optimum of Sec. 5.7.1, w_p=1, w_l=3, "
            "w_f=2, w_z=10, w_u=0.4, w_du=0.005, as the thesis varied them) or 'scenario' "
            "(the file's). --set wins over both.",
        ),
    ] = "thesis",
    jobs: Annotated[
        int, typer.Option("--jobs", "-j", min=1, help="Missions run at once (local processes).")
    ] = 2,
    out_dir: Annotated[
        Path | None,
        typer.Option(
            "--out", help="Output folder (default: out/sensitivity-NAME-WEIGHT, NAME the file's)."
        ),
    ] = None,
    overrides: SetOption = None,
    resume: Annotated[
        bool,
        typer.Option("--resume", help="Skip runs stored in --out for the same resolved scenario."),
    ] = False,
    overwrite: OverwriteOption = False,
    quiet: QuietOption = False,
) -> None:
    """Vary one shared NMPC weight of an online_planner scenario, the others at the centre:
    plot coverage, mission duration, control effort and path length against it (thesis Figs.
    5.7.1-5.7.4), the centre's own value in red, to sensitivity.png and sensitivity.json."""
    from mascot.run.executors import open_executor
    from mascot.run.tuning import load_online_scenario, parse_values, run_sensitivity
    from mascot.systems.online_planner.tuning import THESIS_OPTIMUM, check_weight

    try:
        check_weight(weight)
        if centre not in ("thesis", "scenario"):
            raise ConfigError(f"--centre: {centre!r}; allowed: thesis, scenario")
        numbers = parse_values(values)
        path = _scenario_path(scenario)
        at = THESIS_OPTIMUM if centre == "thesis" else None
        inp = load_online_scenario(path, overrides, "sensitivity", centre=at)
        target = out_dir or Path("out") / f"sensitivity-{path.stem}-{weight}"
        with open_executor("local", jobs=jobs) as executor:
            with study_progress(f"sensitivity {weight}", len(numbers), quiet=quiet) as update:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    result = run_sensitivity(inp, weight, numbers, target, max_time_s=max_time,
                                             executor=executor, resume=resume,
                                             overwrite=overwrite, progress=update,
                                             centre=centre)  # fmt: skip
    except ConfigError as err:
        raise _fail(str(err)) from None
    _warn(caught)
    if not quiet:
        from mascot.systems.online_planner.sensitivity import PANELS

        table = Table(title=escape(f"{path.stem}: {weight}, missions capped at {max_time:g} s"),
                      caption="time: mission duration; effort: control effort, sum of |u|^2; "
                      "path: all agents' path length", show_header=True,
                      header_style="bold")  # fmt: skip
        table.add_column(escape(weight), justify="right")
        heads = ("coverage %", "time s", "effort", "path m", "complete")
        for head in heads:
            table.add_column(head, justify="right")
        own = result.scenario
        rows = [(shown(r["value"]) + (" (scenario)" if r["label"] == own["label"] else ""), r)
                for r in result.rows]  # fmt: skip
        if own["label"] == "scenario":  # the scenario's own run, its value not among the rows
            rows.append((f"{', '.join(shown(v) for v in own['values'])} (scenario)", own))
        for value, row in rows:
            cells = [shown(row[k]) for k, _, _ in PANELS] + [shown(row["mission_complete"])]
            table.add_row(escape(value), *(["failed"] * len(cells) if row["error"] else cells))
        out.print(table)
    for label, error in result.failures.items():
        console.print(f"[bold red]failed:[/] {label}: {escape(error)}", highlight=False,
                      soft_wrap=True)  # fmt: skip
    out.print(f"results in {escape(str(result.out_dir))}", highlight=False, soft_wrap=True)
    if result.failures:
        console.print(f"[bold red]error:[/] {len(result.failures)} runs failed; --resume reruns "
                      "only them", highlight=False)  # fmt: skip
        raise typer.Exit(code=1)


@app.command()
def bench(
    quick: Annotated[bool, typer.Option("--quick", help="Shorter measurements.")] = False,
    only: Annotated[
        list[str] | None,
        typer.Option("--only", help="Run these benchmark modules only (e.g. plant, ch6)."),
    ] = None,
) -> None:
    """Measure the performance targets (ratios against baselines measured in the same run)."""
    from mascot.benchmarks import benchmark_modules, run_benchmarks

    names = [m.rsplit(".bench_", 1)[1] for m in benchmark_modules()]
    unknown = [o for o in only or () if o not in names]
    if unknown:
        raise _fail(f"--only: no benchmark {unknown[0]!r}; one of {', '.join(names)}")
    rows = run_benchmarks(quick=quick, console=console, only=only)
    table = Table("benchmark", "measured", "baseline", "ratio", "target", "ok")
    failed = False
    for row in rows:
        failed |= not row.ok
        table.add_row(
            row.name,
            row.measured,
            row.baseline,
            f"{row.ratio:.3g}",
            row.target,
            "yes" if row.ok else "NO",
        )
    out.print(table)
    raise typer.Exit(code=1 if failed else 0)


def _usage_error_line(err) -> str:
    """One line for a command-line usage error (unknown option, missing argument, ...)."""
    ctx = getattr(err, "ctx", None)
    hint = f" (see `{ctx.command_path} --help`)" if ctx is not None else ""
    return f"{err.format_message()}{hint}".replace("\n", " ")


def dispatch(args: list[str]) -> int:
    """Run the command line on `args`; return its exit code. Usage errors become one line;
    an interruption is left to the caller (`main` turns it into 130 / 143)."""
    from typer._click.exceptions import ClickException, NoArgsIsHelpError  # typer is pinned

    command = typer.main.get_command(app)
    try:
        code = command.main(args, prog_name="mascot", standalone_mode=False)
    except NoArgsIsHelpError as err:
        typer.echo(err.ctx.get_help())
        return 0
    except ClickException as err:
        console.print(
            f"[bold red]error:[/] {escape(_usage_error_line(err))}", highlight=False, soft_wrap=True
        )
        return err.exit_code
    except typer.Exit as err:
        return err.exit_code
    return code or 0


def main() -> None:
    """Console-script entry point: signals and usage errors become one line and an exit code."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _interrupt)
    try:
        code = dispatch(sys.argv[1:])
    except BaseException as err:
        if not (_received or _interrupted(err)):
            raise
        code = 0
    if _received or code == 130:  # 130: typer's own KeyboardInterrupt handling
        console.print("interrupted", highlight=False)
        sys.exit(128 + _received[0] if _received else 130)
    sys.exit(code)
