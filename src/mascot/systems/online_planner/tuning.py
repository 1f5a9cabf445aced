"""Tuning of the ch. 5 NMPC weights (thesis Sec. 5.7.1): the shared weights, the search space,
Optuna's objective, Eq. (5.7), and the figure of an optimisation's history.

A *shared* weight (w_p, w_l, w_f, w_z, w_u, w_du) is one number applied to every cost of
Table 5.1 that has it (`weight_overrides`): the thesis reports one value of each for "the
tracking and recovery states". The thesis does not define the three terms of Eq. (5.7); the
choices made here (docs/tuning.md):

    J_coverage   = 1 - coverage_pct / 100          (0 when the whole area is covered)
    J_detachment = detachment_risk_events           (a count: one event outweighs the rest)
    J_simlength  = mission_time_s / simulation.max_time_s   (1 when the time ran out)
    J            = 0.05 J_coverage + 0.9 J_detachment + 0.05 J_simlength

J_detachment counts the thesis' "potential detachment events": an actuation pair's footprint
overlap falling below `recovery.enter_overlap` (every detachment is one). Counting only the
footprints that part (`detachment_events`) let a loose swarm through: a trial with w_l = 0.006,
w_f = 0.014 never parted a pair (the recovery state stopped the leader 79 times, 195 s in
all) and scored J_detachment = 0 (`tests/integration/test_tune.py`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from pydantic import BaseModel

from mascot.errors import ConfigError

__all__ = [
    "OBJECTIVE",
    "SEARCH_SPACE",
    "SHARED_WEIGHTS",
    "THESIS_OPTIMUM",
    "TRIAL_METRICS",
    "check_weight",
    "objective_terms",
    "plot_history",
    "shared_values",
    "trial_metrics",
    "weight_overrides",
]

SHARED_WEIGHTS = ("w_p", "w_l", "w_f", "w_z", "w_u", "w_du")
# The weights Optuna found in Sec. 5.7.1, around which the thesis varies each one in Sec. 5.7
# (Figs. 5.7.1-5.7.4): the sensitivity's default centre (`mascot sensitivity --centre thesis`,
# `mascot reproduce ch5`).
THESIS_OPTIMUM: dict[str, float] = {
    "w_p": 1.0, "w_l": 3.0, "w_f": 2.0, "w_z": 10.0, "w_u": 0.4, "w_du": 0.005,
}  # fmt: skip
# Log-uniform ranges (low, high) searched by `mascot tune`: three decades and more around
# Table 5.1 and the thesis' result (w_p = 1, w_l = 3, w_f = 2, w_z = 10, w_u = 0.4,
# w_du = 0.005), the input weights two decades lower than the state weights.
SEARCH_SPACE: dict[str, tuple[float, float]] = {
    "w_p": (1e-3, 20.0),
    "w_l": (1e-3, 20.0),
    "w_f": (1e-3, 20.0),
    "w_z": (1e-3, 20.0),
    "w_u": (1e-4, 1.0),
    "w_du": (1e-4, 1.0),
}
# The coefficients of Eq. (5.7).
OBJECTIVE: dict[str, float] = {"J_coverage": 0.05, "J_detachment": 0.9, "J_simlength": 0.05}
# Metrics kept with every trial (trials.csv, the study's storage); dotted keys of metrics.json.
TRIAL_METRICS = (
    "coverage_pct",
    "mission_time_s",
    "mission_complete",
    "detachment_events",
    "detachment_risk_events",
    "recovery_entries",
    "time_in_recovery_s",
    "control_effort",
    "path_length_m.total",
    "min_distance_m",
    "uncovered_spots.count",
    "solver_failures",
)

_WEIGHTS_KEY = "nmpc.weights"


def _costs(weights_model: BaseModel) -> dict[str, tuple[str, ...]]:
    """Cost name (leader_tracking, ...) -> the weights it has, in the model's order."""
    model = type(weights_model)
    return {
        name: tuple(field.annotation.model_fields)  # type: ignore[union-attr]
        for name, field in model.model_fields.items()
    }


def check_weight(name: str, option: str = "--weight") -> str:
    """`name` if it is a shared weight, else a one-line ConfigError listing them."""
    if name not in SHARED_WEIGHTS:
        raise ConfigError(
            f"{option}: {name!r} is not a shared weight; allowed: {', '.join(SHARED_WEIGHTS)}"
        )
    return name


def weight_overrides(values: Mapping[str, float], weights_model: BaseModel) -> list[str]:
    """The `--set` strings that give every cost of the scenario's weights (`weights_model`, a
    `WeightsConfig`) that has a shared weight of `values` that value, e.g. {"w_z": 2.0} sets
    w_z in all four costs (leader and follower, tracking and recovery), {"w_p": 1.0} in the
    leader's tracking cost only.

    Every weight of every cost is written, the others with the model's own values: a scenario
    file that sets one weight of a cost gets the rest of that cost, and the other costs, from
    the schema's class defaults (Table 4.1's), not from the section's default (Table 5.1), so
    a partial table would silently change the weights it does not name.
    """
    costs = _costs(weights_model)
    checked: dict[str, float] = {}
    for name, value in values.items():
        check_weight(name, "weight")
        if not any(name in weights for weights in costs.values()):
            raise ConfigError(f"weight: {name!r} is in none of the costs {', '.join(costs)}")
        value = float(value)
        if not math.isfinite(value) or value < 0:
            raise ConfigError(f"weight {name}: must be a finite number >= 0, got {value!r}")
        checked[name] = value
    out = []
    for cost, weights in costs.items():  # cost by cost, as Table 5.1 reads
        own = getattr(weights_model, cost)
        for name in weights:
            value = checked.get(name, float(getattr(own, name)))
            out.append(f"{_WEIGHTS_KEY}.{cost}.{name}={value!r}")
    return out


def shared_values(weights_model: BaseModel) -> dict[str, list[float]]:
    """Shared weight -> the distinct values the costs that have it give it (sorted): one value
    when the costs agree (Table 5.1's w_u = 0.001), several when not (its w_z = 2 and 3)."""
    found: dict[str, set[float]] = {name: set() for name in SHARED_WEIGHTS}
    for cost in _costs(weights_model):
        for name, value in getattr(weights_model, cost).model_dump().items():
            found[name].add(float(value))
    return {name: sorted(v) for name, v in found.items() if v}


def _get(metrics: Mapping[str, Any], dotted: str) -> Any:
    node: Any = metrics
    for part in dotted.split("."):
        node = node[part]
    return node


def trial_metrics(metrics: Mapping[str, Any]) -> dict[str, Any]:
    """The `TRIAL_METRICS` of a mission's metrics (flat, dotted keys)."""
    return {key: _get(metrics, key) for key in TRIAL_METRICS}


def objective_terms(metrics: Mapping[str, Any], *, max_time_s: float) -> dict[str, float]:
    """The three terms of Eq. (5.7) and J from a mission's metrics (see the module's doc);
    ValueError if a metric the objective needs is missing or not finite."""
    try:
        coverage = float(metrics["coverage_pct"])
        detachments = float(metrics["detachment_risk_events"])
        duration = float(metrics["mission_time_s"])
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"the objective needs coverage_pct, detachment_risk_events and "
                         f"mission_time_s in the metrics ({err!r})") from None  # fmt: skip
    terms = {
        "J_coverage": 1.0 - coverage / 100.0,
        "J_detachment": detachments,
        "J_simlength": duration / float(max_time_s),
    }
    if not all(math.isfinite(v) for v in terms.values()):
        raise ValueError(f"the objective's terms are not finite: {terms}")
    return {"J": sum(OBJECTIVE[k] * v for k, v in terms.items()), **terms}


def plot_history(rows: Sequence[Mapping[str, Any]], *, title: str = "") -> Figure:
    """The optimisation history: J per trial (log scale) with the running best on top, and
    below it the three terms of Eq. (5.7) per trial, the best trial circled in red. `rows`
    are trials.csv's (trial, state, J, J_coverage, J_detachment, J_simlength); a failed trial
    is a grey tick on the axis."""
    fig = Figure(figsize=(10.0, 7.5), layout="constrained")
    grid = fig.add_gridspec(2, 3, height_ratios=[1.4, 1.0])
    ax = fig.add_subplot(grid[0, :])
    done = [r for r in rows if r.get("state") == "COMPLETE" and r.get("J") is not None]
    failed = [int(r["trial"]) for r in rows if r.get("state") == "FAIL"]
    n = [int(r["trial"]) for r in done]
    j = np.array([float(r["J"]) for r in done])
    best_k = int(np.argmin(j)) if len(j) else None
    if len(j):
        ax.scatter(n, j, s=22, color="tab:blue", label="J of the trial", zorder=3)
        ax.step(n, np.minimum.accumulate(j), where="post", color="tab:red", linewidth=1.8,
                label=f"best so far (trial {n[best_k]}: J = {j[best_k]:.4g})")  # fmt: skip
        ax.set_yscale("log")
    if failed:
        ax.plot(failed, np.full(len(failed), 0.0), "|", color="gray", markersize=14,
                transform=ax.get_xaxis_transform(), clip_on=False,
                label=f"failed trial ({len(failed)})")  # fmt: skip
    ax.set_xlabel("trial")
    ax.set_ylabel("J (Eq. 5.7)")
    ax.set_title(title or "Optuna optimisation history")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best")  # not over the last trials
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    panels = (
        ("J_coverage", "1 - coverage % / 100", "tab:green"),
        ("J_detachment", "detachment events", "tab:orange"),
        ("J_simlength", "mission time / max time", "tab:purple"),
    )
    for col, (key, meaning, color) in enumerate(panels):
        sub = fig.add_subplot(grid[1, col], sharex=ax)
        values = [float(r[key]) for r in done]
        sub.scatter(n, values, s=14, color=color)
        if best_k is not None:
            sub.scatter([n[best_k]], [values[best_k]], s=90, facecolors="none",
                        edgecolors="tab:red", linewidths=1.8, label="best trial")  # fmt: skip
            sub.legend(loc="best", fontsize="small")
        top = max(values, default=0.0) or 1.0  # the terms are >= 0: show them from 0
        sub.set_ylim(-0.05 * top, 1.1 * top)
        sub.set_title(f"{key} = {meaning}\n(x {OBJECTIVE[key]:g} in J)", fontsize="medium")
        sub.set_xlabel("trial")
        sub.grid(True, alpha=0.3)
        if key == "J_detachment":
            sub.yaxis.set_major_locator(MaxNLocator(integer=True))
    return fig
