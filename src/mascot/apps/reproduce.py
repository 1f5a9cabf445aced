"""`mascot reproduce <study>`: run a study's missions and write its report beside the thesis.

A study (`Reproduction`) is a plan (a list of runs, each a shipped scenario plus overrides), a
summary of the runs' metrics (a JSON-able dict, with any figures drawn into the output folder)
and markdown blocks rendered from that summary alone. Runs are independent, so they go to a
process pool; each writes its own metrics file, and a run whose metrics already exist for the
same resolved scenario is not run again (an interrupted study resumes where it stopped).

With `docs`, the summary is also written to `docs/studies/<study>.json` and every block marked
`<!-- reproduce:<study>:<block> -->` ... `<!-- /reproduce:<study>:<block> -->` in `docs/*.md`
and the README is replaced by its rendering, so the published tables are the study's output
(`tests/unit/test_docs.py` re-renders them from the committed summaries).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import re
import shutil
import tempfile
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mascot.apps.folders import check_output_folder, is_mascot_folder, write_marker
from mascot.errors import ConfigError
from mascot.scenarios.registry import EXPERIMENTS_DIR

__all__ = [
    "Reproduction",
    "Run",
    "doc_blocks",
    "over_seeds",
    "reproduce_study",
    "stat",
    "update_doc_blocks",
    "write_atomic",
]

_BLOCK = re.compile(
    r"(<!-- reproduce:(?P<study>[\w-]+):(?P<block>[\w-]+) -->\n)(?P<body>.*?)"
    r"(<!-- /reproduce:(?P=study):(?P=block) -->)",
    re.S,
)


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


@dataclass(frozen=True)
class Run:
    """One mission of a study: a shipped scenario, overrides, and whether to keep its plots."""

    label: str
    scenario: str  # file stem in experiments/
    overrides: tuple[str, ...] = ()
    keep_folder: bool = False  # write the full run folder (trace + plots), not only metrics

    def load(self):
        from mascot.scenarios.loading import load_scenario

        return load_scenario(EXPERIMENTS_DIR / f"{self.scenario}.toml", list(self.overrides))

    def execute(self, out_dir: Path, *, fresh: bool = False, overwrite: bool = False) -> dict:
        """Run (or reuse) this mission; return its metrics."""
        from mascot.apps.pipeline import run_scenario, scenario_sha256, simulate

        sc = self.load()
        # Reuse a stored run only if it was made from the same resolved scenario: an edited
        # scenario file (or a changed default) must not leave stale numbers in the report.
        digest = scenario_sha256(sc)
        metrics_file = out_dir / "runs" / f"{self.label}.json"
        if metrics_file.is_file() and not fresh:
            stored = json.loads(metrics_file.read_text())
            if stored.pop("scenario_sha256", None) == digest:
                return stored
        if self.keep_folder:
            metrics = run_scenario(sc, out_dir / self.label, overwrite=overwrite).metrics
        else:
            metrics = simulate(sc).metrics
        metrics_file.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(metrics_file, json.dumps({**metrics, "scenario_sha256": digest}, indent=2))
        return metrics


def _execute(args: tuple[Run, Path, bool, bool]) -> dict:
    run, out_dir, fresh, overwrite = args
    return run.execute(out_dir, fresh=fresh, overwrite=overwrite)


@dataclass(frozen=True)
class Reproduction:
    """A study: its runs, the summary of their metrics, and the blocks rendered from it."""

    title: str
    runs: Callable[..., list[Run]]  # runs(quick=bool)
    # summarise(results by label, output folder) -> JSON-able dict; may draw figures there
    summarise: Callable[[dict[str, dict], Path], dict]
    render: Callable[[dict], dict[str, str]]  # block name -> markdown, from the summary alone
    figures: tuple[str, ...] = ()  # PNG files `summarise` writes, linked from report.md
    # With --docs, these files of the study folder are copied to docs/img under these names.
    docs_figures: dict[str, str] = field(default_factory=dict)


def over_seeds(results: dict[str, dict], prefix: str, key: str) -> list:
    """`key` of every run labelled `<prefix>_seed<k>`, in order of k."""
    labels = sorted((k for k in results if k.rsplit("_seed", 1)[0] == prefix),
                    key=lambda k: int(k.rsplit("seed", 1)[1]))  # fmt: skip
    return [results[k][key] for k in labels]


def stat(values: list[float], digits: int = 2) -> str:
    """ "mean ± sample std" of values (just the mean for one value)."""
    a = np.asarray(values, dtype=float)
    mean = f"{a.mean():.{digits}f}"
    return mean if len(a) == 1 else f"{mean} ± {a.std(ddof=1):.{digits}f}"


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


def _check_study_folder(out_dir: Path, runs: list[Run], *, overwrite: bool) -> None:
    """Before any work: the study folder is new, empty or an earlier run of a study, and no
    run folder it will write would replace a user's file."""
    if is_mascot_folder(out_dir, "reproduction"):
        check_output_folder(out_dir, overwrite=True)  # protected paths, files, writability
    else:
        check_output_folder(out_dir, overwrite=overwrite)
    for run in runs:
        if run.keep_folder:
            check_output_folder(out_dir / run.label, overwrite=overwrite)


def reproduce_study(
    name: str,
    runs: list[Run],
    out_dir: Path,
    *,
    jobs: int = 2,
    fresh: bool = False,
    docs: Path | None = None,
    overwrite: bool = False,
    progress: Callable[[float, float], None] | None = None,
) -> Path:
    """Run (or reuse) the runs of study `name` into `out_dir`; write report.md and
    summary.json there (and into `docs`); return the report's path.

    Every scenario, the output folders and the docs' markers are checked before any run.
    """
    from mascot.apps.pipeline import runner_for
    from mascot.apps.studies import load_study

    plan = load_study(name)
    for run in runs:
        try:
            sc = run.load()
            runner_for(sc).check(sc)
        except ConfigError as err:
            raise ConfigError(f"study {name}, run {run.label}: {err}") from None
    _check_study_folder(out_dir, runs, overwrite=overwrite)
    if docs is not None and not docs.is_dir():
        raise ConfigError(f"--docs {docs}: not a folder")
    out_dir.mkdir(parents=True, exist_ok=True)
    if not is_mascot_folder(out_dir, "reproduction"):
        write_marker(out_dir, "reproduction", study=name)
    results = _execute_all(runs, out_dir, jobs=jobs, fresh=fresh, overwrite=overwrite,
                           progress=progress)  # fmt: skip
    summary = plan.summarise(results, out_dir)
    blocks = plan.render(summary)
    write_atomic(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    report = out_dir / "report.md"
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


def _execute_all(runs, out_dir, *, jobs, fresh, overwrite, progress) -> dict[str, dict]:
    results: dict[str, dict] = {}
    tasks = [(r, out_dir, fresh, overwrite) for r in runs]
    pool = ProcessPoolExecutor(max_workers=jobs) if jobs > 1 else None
    iterator = pool.map(_execute, tasks) if pool else map(_execute, tasks)
    try:
        for k, (run, metrics) in enumerate(zip(runs, iterator, strict=True)):
            results[run.label] = metrics
            if progress is not None:
                progress(k + 1, len(runs))
    except BaseException:
        # Interrupted or failed: stop the workers now (each removes its own staging folder
        # on SIGTERM) instead of waiting for their current missions to finish.
        for child in multiprocessing.active_children():
            child.terminate()
        raise
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
    return results
