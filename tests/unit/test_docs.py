"""docs/scenarios.md documents every scenario key; every shipped scenario is valid."""

import typing
from pathlib import Path

import pytest
from pydantic import BaseModel

from mascot.run.compare import is_comparison, load_comparison
from mascot.run.registry import SCENARIO_MODELS
from mascot.run.scenarios import load_scenario
from mascot.run.sweep import is_sweep, load_sweep
from mascot.scenarios.comparison_schema import ComparedRun, ComparisonFile
from mascot.scenarios.files import named_scenarios
from mascot.scenarios.schema import range_of
from mascot.scenarios.sweep_schema import SweepFile

DOC = (Path(__file__).resolve().parents[2] / "docs" / "scenarios.md").read_text()


def _fields(model: type[BaseModel], prefix: str = ""):
    """(dotted key, field) of every leaf key of a scenario model."""
    for name, field in model.model_fields.items():
        args = typing.get_args(field.annotation) or (field.annotation,)
        subs = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
        if subs:
            for sub in subs:
                yield from _fields(sub, f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}", field


def _keys(model: type[BaseModel]):
    return (key for key, _ in _fields(model))


@pytest.mark.parametrize(
    "model", [*SCENARIO_MODELS.values(), ComparisonFile, ComparedRun, SweepFile]
)
def test_every_key_is_documented(model):
    missing = sorted({k for k in _keys(model) if f"`{k}`" not in DOC})
    assert not missing


@pytest.mark.parametrize("model", list(SCENARIO_MODELS.values()))
def test_every_range_is_documented_beside_its_key(model):
    """A key declared with a physical `Range` has that range, as its error message states it,
    in a row of docs/scenarios.md that names the key."""
    rows = [line for line in DOC.splitlines() if line.startswith("|")]
    wrong = []
    for key, field in _fields(model):
        bounds = range_of(field)
        if bounds is None:
            continue
        low, high, open_low = bounds
        shown = f"{'(' if open_low else '['}{low:g}, {high:g}]"
        if not any(f"`{key}`" in row and shown in row for row in rows):
            wrong.append(f"{key} {shown}")
    assert not wrong


@pytest.mark.parametrize("path", list(named_scenarios().values()), ids=lambda p: p.stem)
def test_shipped_scenarios_load(path):
    if is_comparison(path):
        sc = load_comparison(path).spec
    elif is_sweep(path):
        sc = load_sweep(path).spec
    else:
        sc = load_scenario(path)
    assert sc.name == path.stem


ROOT = Path(__file__).resolve().parents[2]
MARKED = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _blocks():
    from mascot.run.reproduce import doc_blocks

    for path in MARKED:
        for study, block, body in doc_blocks(path.read_text(encoding="utf-8")):
            yield pytest.param(path, study, block, body, id=f"{path.name}:{study}:{block}")


@pytest.mark.parametrize(("path", "study", "block", "body"), list(_blocks()))
def test_published_tables_are_what_the_committed_study_summaries_render(path, study, block, body):
    """Each marked block is the rendering of docs/studies/<study>.json, the summary that
    `mascot reproduce <study> --docs docs` wrote: no table is typed by hand or left stale."""
    import json

    from mascot.run.registry import load_study

    summary = json.loads((ROOT / "docs" / "studies" / f"{study}.json").read_text())
    assert body.rstrip("\n") == load_study(study).render(summary)[block].rstrip("\n")


def test_every_study_is_published():
    from mascot.run.registry import STUDIES

    published = {study for _, study, _, _ in (p.values for p in _blocks())}
    assert published == set(STUDIES)


def test_the_readme_agent_example_runs_and_its_agents_pass_the_conformance_check():
    """The README's example is code a user copies: it runs, its agents meet, and they pass
    `check_agent` (replay, degraded inboxes, schedule, bounds)."""
    import re

    import numpy as np

    from mascot.seeds import child_seeds
    from mascot.testing import check_agent

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    code = re.search(r"## Agents that talk.*?```python\n(.*?)```", text, re.S).group(1)
    scope: dict = {}
    exec(code, scope)  # noqa: S102
    run = scope["run"]
    spread = np.ptp(run.states[:, :, :2], axis=1).max(axis=1)
    assert spread[-1] < 0.01 * spread[0]  # they meet
    agents = [scope["Rendezvous"](i) for i in range(3)]
    plant = scope["ModelPlant"](scope["SingleIntegrator"](0.1), scope["x0"])
    executor = scope["LockstepExecutor"](agents, plant, lambda k, t, p: list(p.positions), ts=0.1)
    trace = executor.run(20, record_calls=[1])
    check_agent(lambda: scope["Rendezvous"](1), trace.calls[1], seed=child_seeds(0, 3)[1])
