"""The `mascot` command line: a thin shell over library calls.

Every subcommand returns an exit code: 0 on success, 2 on bad input (one line on stderr, no
traceback), 1 when a check it runs fails.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from mascot.errors import ConfigError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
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
QuietOption = Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar or summary.")]


def _fail(message: str) -> typer.Exit:
    console.print(f"[bold red]error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    return typer.Exit(code=2)


@contextmanager
def progress_bar(description: str, total: float, *, quiet: bool) -> Iterator:
    """Yield a callback `update(done, total)` drawing a rich progress bar (nothing if quiet)."""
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
        task = bar.add_task(description, total=total, info="")

        def update(done: float, total_: float) -> None:
            bar.update(task, completed=done, total=total_, info=f"{done:.0f}/{total_:.0f}")

        yield update


def _flatten(metrics: dict, prefix: str = "") -> Iterator[tuple[str, object]]:
    for key, value in metrics.items():
        if isinstance(value, dict):
            yield from _flatten(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


def _shown(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return "[" + ", ".join(_shown(v) for v in value) + "]"
    return str(value)


def _summary(metrics: dict) -> Table:
    table = Table(show_header=True, header_style="bold")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for key, value in _flatten(metrics):
        table.add_row(key, _shown(value))
    return table


@app.command()
def run(
    scenario: Annotated[Path, typer.Argument(help="Scenario TOML file (see `mascot list`).")],
    out_dir: Annotated[
        Path | None, typer.Option("--out", help="Output folder [out/<scenario>].")
    ] = None,
    overrides: SetOption = None,
    animate: Annotated[bool, typer.Option("--animate", help="Also write mission.gif.")] = False,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Skip the PNG plots.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print metrics.json to stdout.")] = False,
    quiet: QuietOption = False,
) -> None:
    """Run a scenario and write metrics.json, trace.npz, scenario.resolved.toml and plots."""
    from mascot.apps.pipeline import run_scenario, runner_for
    from mascot.scenarios.loading import load_scenario

    try:
        sc = load_scenario(scenario, overrides)
        target = out_dir or Path("out") / scenario.stem
        horizon = runner_for(sc).horizon(sc)
        with progress_bar(f"{sc.name}", horizon, quiet=quiet) as update:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                result = run_scenario(
                    sc,
                    target,
                    progress=update,
                    plots=False if no_plots else None,
                    animate=animate or None,
                )
    except ConfigError as err:
        raise _fail(str(err)) from None
    for w in {str(w.message) for w in caught}:
        console.print(f"[yellow]warning:[/] {escape(w)}", highlight=False)
    if as_json:
        out.print_json(json.dumps(result.metrics))
    elif not quiet:
        out.print(_summary(result.metrics))
        out.print(f"results in [bold]{result.out_dir}[/]")


@app.command()
def validate(
    scenario: Annotated[Path, typer.Argument(help="Scenario TOML file.")],
    overrides: SetOption = None,
) -> None:
    """Check a scenario or comparison file (and overrides) without running it."""
    from mascot.apps.compare import is_comparison, load_comparison
    from mascot.apps.pipeline import runner_for
    from mascot.scenarios.loading import load_scenario

    try:
        if is_comparison(scenario):
            spec = load_comparison(scenario, overrides)
            scenarios = [sc for _, sc in spec.scenarios]
            what = spec.spec.description
        else:
            scenarios = [load_scenario(scenario, overrides)]
            what = scenarios[0].description or scenarios[0].kind
        for sc in scenarios:
            runner_for(sc).check(sc)
    except ConfigError as err:
        raise _fail(str(err)) from None
    out.print(f"{escape(str(scenario))}: valid ({escape(what)})")


@app.command(name="list")
def list_scenarios() -> None:
    """List the named scenarios shipped in experiments/."""
    import tomllib

    from mascot.scenarios.registry import named_scenarios

    table = Table("name", "file", "description")
    for name, path in named_scenarios().items():
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        table.add_row(name, str(path.relative_to(path.parents[1])), data.get("description", ""))
    out.print(table)


@app.command()
def reproduce(
    chapter: Annotated[str, typer.Argument(help="Which thesis results: ch4.")],
    out_dir: Annotated[
        Path | None, typer.Option("--out", help="Output folder [out/reproduce_<chapter>].")
    ] = None,
    quick: Annotated[bool, typer.Option("--quick", help="Fewer seeds (1 instead of 5).")] = False,
    jobs: Annotated[int, typer.Option("--jobs", "-j", min=1, help="Parallel processes.")] = 2,
    fresh: Annotated[
        bool, typer.Option("--fresh", help="Rerun every run (stored runs are otherwise reused).")
    ] = False,
    quiet: QuietOption = False,
) -> None:
    """Reproduce a chapter's tables and figures beside the thesis' numbers (report.md).

    A run whose metrics are stored for the same resolved scenario is reused; after changing
    the code, use --fresh."""
    from mascot.apps.reproduce import REPRODUCTIONS

    if chapter not in REPRODUCTIONS:
        raise _fail(
            f"chapter: {chapter!r} has no reproduction; allowed: {', '.join(REPRODUCTIONS)}"
        )
    target = out_dir or Path("out") / f"reproduce_{chapter}"
    plan = REPRODUCTIONS[chapter]
    if fresh:
        shutil.rmtree(target / "runs", ignore_errors=True)
    try:
        runs = plan.runs(quick=quick)
        with progress_bar(f"reproduce {chapter}", len(runs), quiet=quiet) as update:
            report = plan.execute(runs, target, jobs=jobs, progress=update)
    except ConfigError as err:
        raise _fail(str(err)) from None
    if not quiet:
        typer.echo(report.read_text())
        out.print(f"report in [bold]{report}[/]")


@app.command()
def compare(
    comparison: Annotated[Path, typer.Argument(help="Comparison TOML file (kind = comparison).")],
    out_dir: Annotated[
        Path | None, typer.Option("--out", help="Output folder [out/<comparison>].")
    ] = None,
    overrides: SetOption = None,
    quiet: QuietOption = False,
) -> None:
    """Run several strategies on the same path and bandwidth; compare area and circularity."""
    from mascot.apps.compare import HEADLINE_KEYS, load_comparison, run_comparison
    from mascot.apps.pipeline import runner_for

    try:
        spec = load_comparison(comparison, overrides)
        target = out_dir or Path("out") / comparison.stem
        with contextlib.ExitStack() as stack:

            def bar(label: str):
                stack.close()  # one live progress bar at a time: finish the previous run's
                sc = dict(spec.scenarios)[label]
                return stack.enter_context(
                    progress_bar(label, runner_for(sc).horizon(sc), quiet=quiet)
                )

            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                table = run_comparison(spec, target, progress=bar)
    except ConfigError as err:
        raise _fail(str(err)) from None
    for w in {str(w.message) for w in caught}:
        console.print(f"[yellow]warning:[/] {escape(w)}", highlight=False)
    if quiet:
        return
    view = Table(show_header=True, header_style="bold")
    view.add_column("metric")
    for label in table:
        view.add_column(escape(label), justify="right")
    for key in HEADLINE_KEYS:
        view.add_row(key, *(_shown(table[label][key]) for label in table))
    out.print(view)
    out.print(f"results in [bold]{target}[/]")


@app.command()
def bench(
    quick: Annotated[bool, typer.Option("--quick", help="Shorter measurements.")] = False,
) -> None:
    """Measure the performance targets (ratios against baselines measured in the same run)."""
    from mascot.apps.bench import run_benchmarks

    try:
        rows = run_benchmarks(quick=quick, console=console)
    except ConfigError as err:
        raise _fail(str(err)) from None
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


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except KeyboardInterrupt:
        console.print("interrupted")
        sys.exit(130)
