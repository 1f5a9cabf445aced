"""docs/scenarios.md documents every scenario key; every shipped scenario is valid."""

import typing
from pathlib import Path

import pytest
from pydantic import BaseModel

from mascot.apps.compare import is_comparison, load_comparison
from mascot.scenarios.comparison_schema import ComparedRun, ComparisonFile
from mascot.scenarios.loading import load_scenario
from mascot.scenarios.registry import SCENARIO_MODELS, named_scenarios

DOC = (Path(__file__).resolve().parents[2] / "docs" / "scenarios.md").read_text()


def _keys(model: type[BaseModel], prefix: str = ""):
    for name, field in model.model_fields.items():
        args = typing.get_args(field.annotation) or (field.annotation,)
        subs = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
        if subs:
            for sub in subs:
                yield from _keys(sub, f"{prefix}{name}.")
        else:
            yield f"{prefix}{name}"


@pytest.mark.parametrize("model", [*SCENARIO_MODELS.values(), ComparisonFile, ComparedRun])
def test_every_key_is_documented(model):
    missing = sorted({k for k in _keys(model) if f"`{k}`" not in DOC})
    assert not missing


@pytest.mark.parametrize("path", list(named_scenarios().values()), ids=lambda p: p.stem)
def test_shipped_scenarios_load(path):
    sc = load_comparison(path).spec if is_comparison(path) else load_scenario(path)
    assert sc.name == path.stem
