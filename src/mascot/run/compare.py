"""`mascot compare <file>`: fly several strategies over the same ground and compare them.

Each run is a full `mascot run` (its own folder with metrics, trace and plots); the comparison
adds `comparison.json` (the headline numbers side by side: the metrics every run's result
declares in its `HEADLINE_METRICS`), the covered areas on one map
(Fig. 7.4.5) and CP(t) of every run (Fig. 7.4.6), and `report.md`. The output folder is built
in a hidden sibling and renamed into place, so a failed comparison leaves nothing behind.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel

from mascot.errors import ConfigError
from mascot.run.registry import runner_for
from mascot.run.scenarios import load_scenario, scenario_model
from mascot.scenarios.comparison_schema import ComparisonFile
from mascot.scenarios.loading import read_toml, validate

__all__ = ["Comparison", "is_comparison", "load_comparison", "run_comparison"]


@dataclass(frozen=True)
class Comparison:
    spec: ComparisonFile
    scenarios: list[tuple[str, BaseModel]]  # (label, resolved scenario)

    @property
    def headline_keys(self) -> tuple[str, ...]:
        """The metrics compared: those every run's result declares, in the first's order."""
        declared = [runner_for(sc).result.HEADLINE_METRICS for _, sc in self.scenarios]
        return tuple(k for k in declared[0] if all(k in d for d in declared[1:]))


def is_comparison(path: str | Path) -> bool:
    """Whether a readable TOML file declares `kind = "comparison"` (False if unreadable)."""
    try:
        return read_toml(Path(path)).get("kind") == "comparison"
    except ConfigError:
        return False


def load_comparison(path: str | Path, overrides: list[str] | None = None) -> Comparison:
    """Read a comparison file and its scenarios; check the `same` sections agree."""
    path = Path(path)
    data = read_toml(path, "comparison file")
    if data.get("kind") != "comparison":
        raise ConfigError(f"kind: {str(path)!r} is not a comparison file; run it with mascot run")
    spec = validate(ComparisonFile, data)
    folders: dict[str, str] = {}
    for k, run in enumerate(spec.runs):
        slug = _slug(run.label)
        if not slug:
            raise ConfigError(
                f"runs[{k}].label: {run.label!r} has no letter or digit to name its folder"
            )
        if slug in folders:
            raise ConfigError(
                f"runs[{k}].label: {run.label!r} names the same run folder ({slug!r}) as "
                f"{folders[slug]!r}; give every run its own label"
            )
        folders[slug] = run.label
    scenarios, used = [], set()
    for k, run in enumerate(spec.runs):
        try:
            file = path.parent / run.scenario
            sections = scenario_model(read_toml(file)).model_fields
            # A command-line key goes to every run whose strategy has its section (grid.* to
            # grid runs, nmpc.* to NMPC runs, path.* to all), so one --set tunes one strategy.
            mine = [o for o in overrides or [] if o.split("=", 1)[0].split(".")[0] in sections]
            used.update(mine)
            sc = load_scenario(file, [*run.set, *mine])
        except ConfigError as err:
            raise ConfigError(f"runs[{k}] ({run.label}): {err}") from None
        scenarios.append((run.label, sc))
    for item in overrides or []:
        if item not in used:
            raise ConfigError(f"--set {item}: no run of the comparison has this key")
    first_label, first = scenarios[0]
    for label, sc in scenarios[1:]:
        for key in spec.same:
            a, b = first.model_dump(mode="json")[key], sc.model_dump(mode="json")[key]
            if a != b:
                raise ConfigError(
                    f"same: {key} differs between {first_label!r} and {label!r} "
                    f"({a} vs {b}); set it equal in runs[].set or drop it from `same`"
                )
    return Comparison(spec, scenarios)


def _slug(label: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", label.lower()).strip("_")


def run_comparison(
    comparison: Comparison,
    out_dir: str | Path,
    *,
    progress: Callable[[str], Callable[[float, float], None] | None] | None = None,
    overwrite: bool = False,
) -> dict[str, dict]:
    """Run every scenario into `out_dir/<label>/`, then the side-by-side outputs.

    `progress(label)` may return a progress callback for that run. Returns
    {label: {headline key: value}} (also written as comparison.json). Every scenario and the
    output folder are checked before the first run starts.
    """
    from mascot.plots.comparison import comparison_figures
    from mascot.run.folders import check_output_folder, staged_folder
    from mascot.run.pipeline import run_scenario

    for label, sc in comparison.scenarios:
        try:
            runner_for(sc).check(sc)
        except ConfigError as err:
            raise ConfigError(f"runs ({label}): {err}") from None
    check_output_folder(Path(out_dir), overwrite=overwrite)
    with staged_folder(Path(out_dir), kind="comparison", overwrite=overwrite) as tmp:
        table, results, keys = {}, {}, comparison.headline_keys
        for label, sc in comparison.scenarios:
            output = run_scenario(sc, tmp / _slug(label), progress=progress and progress(label))
            table[label] = {key: output.metrics.get(key) for key in keys}
            results[label] = output.result
        (tmp / "comparison.json").write_text(json.dumps(table, indent=2) + "\n")
        (tmp / "report.md").write_text(_report(comparison, table))
        comparison_figures(results, tmp, sample_s=comparison.spec.sample_s)
    return table


def _report(comparison: Comparison, table: dict[str, dict]) -> str:
    labels = list(table)
    lines = [
        f"# {comparison.spec.name}",
        "",
        comparison.spec.description,
        "",
        f"Same in every run: {', '.join(comparison.spec.same)}.",
        "",
        "| metric | " + " | ".join(labels) + " |",
        "| --- |" + " ---: |" * len(labels),
    ]
    keys = list(table[labels[0]])
    for key in keys:
        cells = [table[label][key] for label in labels]
        shown = [f"{v:.4g}" if isinstance(v, float) else str(v) for v in cells]
        lines.append(f"| {key} | " + " | ".join(shown) + " |")
    base = table[labels[-1]]
    for label in labels[:-1]:
        for key in keys:
            a, b = table[label][key], base[key]
            if isinstance(a, float) and isinstance(b, float) and b > 0:
                lines.append(f"\n{label} / {labels[-1]}, {key}: {a / b:.3f}")
    lines += [
        "",
        "Figures: coverage_comparison.png (Fig. 7.4.5), circularity_comparison.png "
        "(Fig. 7.4.6); each run's own folder holds its metrics, trace and plots.",
        "",
    ]
    return "\n".join(lines)
