"""What a study runs, as plain data: one `RunSpec` per run, child seeds, sweep points.

A spec carries the fully resolved scenario (every default filled in) as a JSON-able dict and
the contents of the data files it reads, never a path to a scenario file: a worker on another
machine rebuilds the run from the spec alone, with only the package installed. Its hash
(`RunSpec.sha256`) names the run's inputs exactly, so a study resumes by skipping runs whose
stored record has the same hash.
"""

from __future__ import annotations

import hashlib
import itertools
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import BaseModel

__all__ = ["DATA_FILE_KEYS", "RunSpec", "product_points"]

# Scenario keys that name a data file the run reads (a CSV profile). A spec carries the
# file's contents, so a remote worker that has no such path can still run it.
DATA_FILE_KEYS = ("profiles.file",)


def _get(data: dict[str, Any], dotted: str) -> Any:
    node: Any = data
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _with(data: dict[str, Any], dotted: str, value: Any) -> dict[str, Any]:
    """A copy of `data` with the existing key `dotted` set to `value` (tables copied on the
    way down, so the spec's own scenario is never changed)."""
    head, _, rest = dotted.partition(".")
    return {**data, head: _with(data[head], rest, value) if rest else value}


@dataclass(frozen=True)
class RunSpec:
    """One run of a study: its label (the record's folder name), the resolved scenario as a
    dict, its seed, whether to keep its full run folder, the data files it reads, and what
    sets it apart from the study's other runs (named in its error, if it fails)."""

    label: str
    scenario: dict[str, Any]  # scenario.model_dump(mode="json", exclude_none=True)
    seed: int
    keep_folder: bool = False  # trace, plots and metrics in <study>/<label>/, not only metrics
    data_files: dict[str, str] = field(default_factory=dict)  # dotted key -> file contents
    what: str = ""  # e.g. "sensors.bits=12, seed=1234" (not hashed: it names, it is no input)

    @classmethod
    def from_scenario(
        cls, label: str, scenario: BaseModel, *, keep_folder: bool = False, what: str = ""
    ):
        """The spec of a validated scenario model (what `load_scenario` returns)."""
        data = scenario.model_dump(mode="json", exclude_none=True)
        files = {}
        for key in DATA_FILE_KEYS:
            path = _get(data, key)
            if isinstance(path, str) and path and Path(path).is_file():
                files[key] = Path(path).read_text(encoding="utf-8")
        return cls(label, data, scenario.seed, keep_folder, files, what)

    @cached_property
    def sha256(self) -> str:
        """Hash of the resolved scenario as TOML (what `scenario.resolved.toml` holds) and of
        the data files' contents: equal hashes, same run. Without data files it equals
        `mascot.run.pipeline.scenario_sha256` of the scenario."""
        digest = hashlib.sha256(tomli_w.dumps(self.scenario).encode())
        for key in sorted(self.data_files):
            digest.update(f"\0{key}\0{self.data_files[key]}".encode())
        return digest.hexdigest()

    def scenario_in(self, folder: Path) -> dict[str, Any]:
        """The scenario with every data file written into `folder` and its key pointed there
        (what a worker parses: the original path may not exist on its machine)."""
        data = self.scenario
        for k, (key, text) in enumerate(sorted(self.data_files.items())):
            path = folder / f"data{k}_{Path(str(_get(data, key))).name}"
            path.write_text(text, encoding="utf-8")
            data = _with(data, key, str(path))
        return data


def product_points(vary: dict[str, list[Any]]) -> list[dict[str, Any]]:
    """Every combination of the values of `vary` (dotted key -> values), the first key
    varying slowest; one empty point when nothing varies."""
    keys = list(vary)
    return [dict(zip(keys, values, strict=True)) for values in itertools.product(*vary.values())]
