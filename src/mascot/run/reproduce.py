"""`mascot reproduce <study>`: run a study's missions and write its report beside the thesis.

A study (`mascot.specs.study.Reproduction`) is a plan (a list of runs, each a shipped
scenario plus overrides), a summary of the runs' metrics (a JSON-able dict, with any figures
drawn into the output folder) and markdown blocks rendered from that summary alone. The runs
go through the study engine (`mascot.run.engine`): local processes or a Dask cluster, one
record per run in runs/<label>/, and a run whose metrics already exist for the same resolved
scenario is not run again (an interrupted study resumes where it stopped).

A run that fails is recorded (runs/<label>/error.json) and the other runs go on. A study
with a failed run is not summarised: its tables compare every case with the thesis, and a
table with a hole would read as a result. Its report.md and summary.json list the failures
instead, the docs are left as they were, and `StudyIncomplete` is raised; running the study
again reruns only the failed runs.

With `docs`, the summary is also written to `docs/studies/<study>.json` and every block marked
`<!-- reproduce:<study>:<block> -->` ... `<!-- /reproduce:<study>:<block> -->` in `docs/*.md`
and the README is replaced by its rendering, so the published tables are the study's output
(`tests/unit/test_docs.py` re-renders them from the committed summaries).
"""

from __future__ import annotations

import json
import os
import re
import shutil
from collections.abc import Callable
from pathlib import Path

from mascot.errors import ConfigError
from mascot.run.engine import Tally, check_study_folder, run_plan, write_atomic
from mascot.run.executors import open_executor
from mascot.run.registry import load_study, runner_for
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.specs.plan import RunSpec
from mascot.specs.study import Reproduction, Run

__all__ = [
    "StudyIncomplete",
    "doc_blocks",
    "reproduce_study",
    "run_spec",
    "update_doc_blocks",
]

_BLOCK = re.compile(
    r"(<!-- reproduce:(?P<study>[\w-]+):(?P<block>[\w-]+) -->\n)(?P<body>.*?)"
    r"(<!-- /reproduce:(?P=study):(?P=block) -->)",
    re.S,
)


def run_spec(run: Run) -> RunSpec:
    """A study's run as the engine takes it: the resolved scenario, checked as `mascot run`
    checks it before it starts."""
    sc = load_scenario(EXPERIMENTS_DIR / f"{run.scenario}.toml", list(run.overrides))
    runner_for(sc).check(sc)
    return RunSpec.from_scenario(run.label, sc, keep_folder=run.keep_folder)


class StudyIncomplete(Exception):
    """Some runs of a study failed: the others are stored, the report lists the failures."""

    def __init__(self, report: Path, failures: dict[str, str], runs: int) -> None:
        super().__init__(f"{len(failures)} of {runs} runs failed (listed in {report})")
        self.report = report
        self.failures = failures


def doc_blocks(text: str) -> list[tuple[str, str, str]]:
    """(study, block, body) of every marked block in a markdown text."""
    return [(m["study"], m["block"], m["body"]) for m in _BLOCK.finditer(text)]


def update_doc_blocks(text: str, study: str, blocks: dict[str, str], where: str) -> str:
    """`text` with the body of every block of `study` replaced by its rendering."""

    def body(m: re.Match) -> str:
        if m["study"] != study:
            return m[0]
        if m["block"] not in blocks:
            raise ConfigError(
                f"--docs: {where} marks block {m['block']!r} of {study}, which renders only "
                f"{', '.join(blocks)}"
            )
        return f"{m[1]}{blocks[m['block']].rstrip()}\n{m[5]}"

    return _BLOCK.sub(body, text)


def _doc_files(docs: Path) -> list[Path]:
    readme = docs.parent / "README.md"
    return sorted(docs.glob("*.md")) + ([readme] if readme.is_file() else [])


def _incomplete(plan: Reproduction, name: str, failures: dict[str, str], runs: int) -> str:
    lines = [
        f"# {plan.title}",
        "",
        f"Incomplete: {len(failures)} of {runs} runs failed, so the study's tables are not "
        "drawn (each needs every run). The other runs are stored; "
        f"`mascot reproduce {name}` again reruns only the failed ones.",
        "",
    ]
    return "\n".join([*lines, *(f"- `{label}`: {error}" for label, error in failures.items())])


def reproduce_study(
    name: str,
    runs: list[Run],
    out_dir: Path,
    *,
    jobs: int = 2,
    fresh: bool = False,
    docs: Path | None = None,
    overwrite: bool = False,
    progress: Callable[[Tally], None] | None = None,
    engine: str = "local",
    address: str | None = None,
) -> Path:
    """Run (or reuse) the runs of study `name` into `out_dir`; write report.md and
    summary.json there (and into `docs`); return the report's path.

    Every scenario, the output folders, the docs' markers and the engine (`jobs` local
    processes, or the Dask scheduler at `address`) are checked before any run. If a run
    fails, the others still run; then the report lists the failures and StudyIncomplete
    is raised (nothing is written into `docs`).
    """
    plan = load_study(name)
    with open_executor(engine, jobs=jobs, address=address) as executor:
        specs = []
        for run in runs:
            try:
                specs.append(run_spec(run))
            except ConfigError as err:
                raise ConfigError(f"study {name}, run {run.label}: {err}") from None
        check_study_folder(out_dir, "reproduction", specs, overwrite=overwrite)
        if docs is not None and not docs.is_dir():
            raise ConfigError(f"--docs {docs}: not a folder")
        done = run_plan(specs, out_dir, kind="reproduction", executor=executor,
                        resume=not fresh, overwrite=overwrite, progress=progress,
                        study=name)  # fmt: skip
    report = out_dir / "report.md"
    if done.failures:
        summary = {"complete": False, "runs": len(specs), "failures": done.failures}
        write_atomic(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
        write_atomic(report, _incomplete(plan, name, done.failures, len(specs)) + "\n")
        raise StudyIncomplete(report, done.failures, len(specs))
    summary = plan.summarise(done.metrics, out_dir)
    blocks = plan.render(summary)
    write_atomic(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    figures = [f"![{Path(f).stem}]({f})" for f in plan.figures]
    write_atomic(report, "\n\n".join([f"# {plan.title}", *blocks.values(), *figures]) + "\n")
    if docs is not None:
        (docs / "studies").mkdir(exist_ok=True)
        write_atomic(docs / "studies" / f"{name}.json", json.dumps(summary, indent=2) + "\n")
        (docs / "img").mkdir(exist_ok=True)
        for source, target in plan.docs_figures.items():
            tmp = docs / "img" / f".{target}.tmp"
            shutil.copyfile(out_dir / source, tmp)
            os.replace(tmp, docs / "img" / target)
        for path in _doc_files(docs):
            text = path.read_text(encoding="utf-8")
            new = update_doc_blocks(text, name, blocks, str(path))
            if new != text:
                write_atomic(path, new)
    return report
