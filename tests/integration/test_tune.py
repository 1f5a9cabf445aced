"""`mascot tune` and `mascot sensitivity` (ch. 5, thesis Sec. 5.7): the files they write, the
objective of Eq. (5.7) recomputed from the recorded metrics, resuming a study, failed trials,
and bad input. Missions are a 24 m x 16 m rectangle with N = 2 capped at 90 s (~1 s each)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from mascot.errors import ConfigError
from mascot.run import pipeline
from mascot.run.scenarios import load_scenario
from mascot.run.tuning import _plan_sensitivity, load_online_scenario, run_tune
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.systems.online_planner import SYSTEM
from mascot.systems.online_planner.sensitivity import plot_sensitivity
from mascot.systems.online_planner.tuning import (
    OBJECTIVE,
    SEARCH_SPACE,
    THESIS_OPTIMUM,
    objective_terms,
    weight_overrides,
)

TINY = """name = "tiny"
kind = "swarm"
strategy = "online_planner"
seed = 1

[simulation]
ts_s = 0.1
max_time_s = 90.0

[area]
vertices = [[0, 0], [24, 0], [24, 16], [0, 16]]

[swarm]
n_agents = 2
initial_altitude_m = 6.0
initial_spacing_m = 6.0
"""
COSTS = ("leader_tracking", "follower_tracking", "leader_recovery", "follower_recovery")
TABLE_5_1 = {  # the ch. 5 default weights
    "leader_tracking": {"w_p": 15.0, "w_z": 2.0, "w_u": 0.001, "w_du": 0.001},
    "follower_tracking": {"w_l": 1.5, "w_z": 3.0, "w_u": 0.001, "w_du": 0.001},
    "leader_recovery": {"w_z": 2.0, "w_u": 0.001, "w_du": 0.001},
    "follower_recovery": {"w_l": 3.0, "w_z": 3.0, "w_f": 1.0},
}


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def read_rows(folder: Path) -> list[dict[str, str]]:
    return list(csv.DictReader((folder / "trials.csv").open()))


def weights_of(sc) -> dict[tuple[str, str], float]:
    w = sc.nmpc.weights
    return {(c, k): v for c in COSTS for k, v in getattr(w, c).model_dump().items()}


def check_objective(row: dict[str, str], max_time_s: float) -> None:
    """Eq. (5.7) and its three terms as docs/tuning.md defines them, from the row's metrics."""
    jc, jd, js = (float(row[k]) for k in ("J_coverage", "J_detachment", "J_simlength"))
    assert jc == pytest.approx(1 - float(row["coverage_pct"]) / 100, abs=1e-12)
    assert jd == float(row["detachment_risk_events"])
    assert js == pytest.approx(float(row["mission_time_s"]) / max_time_s, rel=1e-12)
    assert float(row["J"]) == pytest.approx(0.05 * jc + 0.9 * jd + 0.05 * js, rel=1e-12)


def test_weight_overrides_set_a_shared_weight_in_every_cost_that_has_it(tiny):
    sc = load_scenario(tiny)
    before = weights_of(sc)
    assert before == weights_of(load_scenario(tiny, weight_overrides({}, sc.nmpc.weights)))
    after = weights_of(load_scenario(tiny, weight_overrides({"w_z": 5.0}, sc.nmpc.weights)))
    changed = {key for key in before if before[key] != after[key]}
    assert changed == {(c, "w_z") for c in COSTS} and all(after[c, "w_z"] == 5.0 for c in COSTS)
    # w_p is in the leader's tracking cost only; the other weights stay Table 5.1's (a partial
    # table would reset them to the class defaults, Table 4.1's).
    after = weights_of(load_scenario(tiny, weight_overrides({"w_p": 0.25}, sc.nmpc.weights)))
    assert {k for k in before if before[k] != after[k]} == {("leader_tracking", "w_p")}
    assert sc.nmpc.weights.model_dump() == TABLE_5_1
    with pytest.raises(ConfigError, match="w_x.*allowed: w_p, w_l, w_f, w_z, w_u, w_du"):
        weight_overrides({"w_x": 1.0}, sc.nmpc.weights)


def test_tune_writes_a_best_toml_with_the_best_trials_weights(mascot, tiny, tmp_path):
    proc = mascot("tune", tiny, "--trials", "3", "--out", "t", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "t"
    marker = json.loads((out / ".mascot-run").read_text())
    assert marker["kind"] == "tune"
    for name in ("best.toml", "trials.csv", "history.png", "summary.json", "study.db"):
        assert name in marker["files"]
    assert (out / "history.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = read_rows(out)
    assert [(r["trial"], r["state"]) for r in rows] == [(str(k), "COMPLETE") for k in range(3)]
    for row in rows:
        check_objective(row, max_time_s=90.0)
        for name, (low, high) in SEARCH_SPACE.items():
            assert low <= float(row[name]) <= high
    best = min(rows, key=lambda r: float(r["J"]))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["best"]["trial"] == int(best["trial"])
    assert summary["best"]["J"] == float(best["J"])
    assert summary["objective"]["coefficients"] == OBJECTIVE
    assert summary["trials"] == {"requested": 3, "in_study": 3, "complete": 3, "failed": 0,
                                 "run_now": 3, "resumed": 0}  # fmt: skip
    # best.toml: the input scenario with the best trial's weights in every cost that has them.
    tuned = load_scenario(out / "best.toml")
    for (cost, name), value in weights_of(tuned).items():
        assert value == float(best[name]) == summary["best"]["params"][name], (cost, name)
    base = load_scenario(tiny).model_dump()
    again = tuned.model_dump()
    base["nmpc"].pop("weights"), again["nmpc"].pop("weights")
    assert again == base
    check = mascot("validate", out / "best.toml", cwd=tmp_path)
    assert check.returncode == 0, check.stderr
    assert proc.stdout.rstrip().endswith("results in t")


def test_a_study_in_a_storage_is_resumed_up_to_the_trials_asked(mascot, tiny, tmp_path):
    storage = f"sqlite:///{tmp_path / 'tune.db'}"
    args = ("tune", tiny, "--storage", storage, "--study-name", "s")
    first = mascot(*args, "--trials", "2", "--jobs", "2", "--out", "a", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    # The study lives in the storage: another output folder continues it.
    second = mascot(*args, "--trials", "3", "--out", "b", cwd=tmp_path)
    assert second.returncode == 0, second.stderr
    rows_a, rows_b = read_rows(tmp_path / "a"), read_rows(tmp_path / "b")
    assert len(rows_a) == 2 and len(rows_b) == 3
    assert rows_b[:2] == rows_a
    params = [tuple(r[k] for k in SEARCH_SPACE) for r in rows_b]
    assert len(set(params)) == 3  # the resumed session draws new weights
    check_objective(rows_b[2], max_time_s=90.0)
    summary = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert summary["trials"]["resumed"] == 2 and summary["trials"]["run_now"] == 1
    # A finished study runs nothing more; the same study for other missions is refused
    # before anything runs (in this process: each start of the command costs seconds).
    again = run_tune(load_online_scenario(tiny, [], "tune"), tmp_path / "b", trials=3,
                     storage=storage, study_name="s")  # fmt: skip
    assert again.ran == 0 and read_rows(tmp_path / "b") == rows_b
    other = load_online_scenario(tiny, ["swarm.n_agents=3"], "tune")
    with pytest.raises(ConfigError, match="--study-name s: .* other missions"):
        run_tune(other, tmp_path / "c", trials=4, storage=storage, study_name="s")
    assert not (tmp_path / "c").exists()


def test_a_trial_whose_mission_raises_is_recorded_as_failed(tiny, tmp_path, monkeypatch):
    calls = []
    real = pipeline.simulate

    def flaky(scenario, progress=None):
        calls.append(1)
        if len(calls) == 2:
            raise RuntimeError("boom")
        return real(scenario, progress)

    monkeypatch.setattr(pipeline, "simulate", flaky)
    inp = load_online_scenario(tiny, [], "tune")
    tallies = []
    result = run_tune(inp, tmp_path / "t", trials=2, progress=tallies.append)
    rows = read_rows(tmp_path / "t")
    assert [r["state"] for r in rows] == ["COMPLETE", "FAIL"]
    assert rows[1]["error"] == "RuntimeError: boom" and rows[1]["J"] == ""
    assert result.best is not None and result.best["trial"] == 0
    assert tallies[-1].done == 2 and tallies[-1].failed == 1
    assert (tmp_path / "t" / "best.toml").is_file()


def test_a_tuning_whose_every_trial_fails_exits_1_without_best_toml(tiny, tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from mascot.apps.cli import app

    def broken(scenario, progress=None):
        raise RuntimeError("no mission today")

    monkeypatch.setattr(pipeline, "simulate", broken)
    result = CliRunner().invoke(app, ["tune", str(tiny), "--trials", "2", "--out",
                                      str(tmp_path / "t")])  # fmt: skip
    assert result.exit_code == 1
    assert "no trial finished" in result.output and "no mission today" in result.output
    assert [r["state"] for r in read_rows(tmp_path / "t")] == ["FAIL", "FAIL"]
    assert not (tmp_path / "t" / "best.toml").exists()


def test_sensitivity_writes_one_row_per_value_and_the_figure(mascot, tiny, tmp_path):
    values = "0.001,0.1"
    proc = mascot("sensitivity", tiny, "--weight", "w_du", "--values", values, "--max-time",
                  "60", "--jobs", "2", "--centre", "scenario", cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "out" / "sensitivity-tiny-w_du"
    data = json.loads((out / "sensitivity.json").read_text())
    assert data["weight"] == "w_du" and data["values"] == [0.001, 0.1]
    assert data["max_time_s"] == 60.0
    assert [r["value"] for r in data["rows"]] == [0.001, 0.1]
    for row in data["rows"]:
        assert row["error"] is None
        for key in ("coverage_pct", "mission_time_s", "control_effort", "path_length_m"):
            assert isinstance(row[key], float) and math.isfinite(row[key])
        assert 0 < row["mission_time_s"] <= 60.0 and 0 <= row["coverage_pct"] <= 100
        metrics = json.loads((out / "runs" / row["label"] / "metrics.json").read_text())
        assert row["path_length_m"] == metrics["path_length_m"]["total"]
        assert row["control_effort"] == metrics["control_effort"]
    # Table 5.1's w_du is 0.001 in every cost: the red point is that row, not an extra run.
    assert data["scenario_run"]["values"] == [0.001] and data["scenario_run"]["label"] == "v0"
    assert sorted(p.name for p in (out / "runs").iterdir()) == ["v0", "v1"]
    assert (out / "sensitivity.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "(scenario)" in proc.stdout


def test_a_weight_the_costs_disagree_on_gets_a_run_of_the_scenario_itself(tiny):
    """Table 5.1's w_z is 2 in the leader's costs and 3 in the followers': the scenario as it
    is runs once more and is drawn at their geometric mean with a bar across both."""
    inp = load_online_scenario(tiny, [], "sensitivity")
    plan, own, label = _plan_sensitivity(inp, "w_z", [0.1, 1.0], 800.0)
    assert [s.label for s in plan] == ["v0", "v1", "scenario"] and own == [2.0, 3.0]
    assert label == "scenario"
    assert all(s.scenario["simulation"]["max_time_s"] == 800.0 for s in plan)
    assert plan[2].scenario["nmpc"]["weights"] == TABLE_5_1
    panels = {"coverage_pct": 99.0, "mission_time_s": 300.0, "control_effort": 1e3,
              "path_length_m": 500.0, "mission_complete": True, "error": None}  # fmt: skip
    rows = [{"value": v, **panels} for v in (0.1, 1.0)]
    rows[1] = {**rows[1], "mission_complete": False}
    fig = plot_sensitivity("w_z", rows, {"values": own, **panels}, max_time_s=800.0)
    red = [c for c in fig.axes[0].containers if "centre" in c.get_label()]
    assert len(red) == 1 and red[0].has_xerr
    labels = fig.axes[1].get_legend_handles_labels()[1]
    assert "stopped at the 800 s limit" in labels and "the centre's w_z = 2, 3" in labels


def test_the_sensitivity_centre_is_the_thesis_optimum_and_set_wins(tiny):
    """`--centre thesis` (the default): every cost that has a shared weight gets the thesis'
    Optuna value (Sec. 5.7.1) but the varied one, which gets each value; a --set still wins;
    and `mascot reproduce ch5` centres its sensitivity runs there too."""
    from mascot.systems.online_planner.study import SENSITIVITY, ch5_runs

    inp = load_online_scenario(tiny, ["nmpc.weights.leader_tracking.w_p=7.0"], "sensitivity",
                               centre=THESIS_OPTIMUM)  # fmt: skip
    plan, own, label = _plan_sensitivity(inp, "w_u", [0.1, 1.0], 800.0)
    assert own == [0.4] and label == "scenario"
    for spec, w_u in zip(plan, (0.1, 1.0, 0.4), strict=True):
        for cost, weights in spec.scenario["nmpc"]["weights"].items():
            for name, value in weights.items():
                want = w_u if name == "w_u" else THESIS_OPTIMUM[name]
                if (cost, name) == ("leader_tracking", "w_p"):
                    want = 7.0
                assert value == want, (cost, name)
    runs = {r.label: r for r in ch5_runs(quick=True)}
    for weight in SENSITIVITY:
        name = next(n for n in runs if n.startswith(f"sensitivity_{weight}_"))
        value = float(name.rsplit("_", 1)[1])
        sets = dict(s.split("=", 1) for s in runs[name].overrides if s.startswith("nmpc.weights"))
        for key, text in sets.items():
            w = key.rsplit(".", 1)[1]
            assert float(text) == (value if w == weight else THESIS_OPTIMUM[w]), key


SINE = "ch4_sine_n3"
BAD = [
    (("sensitivity", "{tiny}", "--weight", "w_x", "--values", "0.1"),
     ["--weight", "'w_x'", "allowed: w_p, w_l, w_f, w_z, w_u, w_du"]),
    (("sensitivity", "{tiny}", "--weight", "w_u", "--values", ""), ["--values"]),
    (("sensitivity", "{tiny}", "--weight", "w_u", "--values", " , "), ["--values"]),
    (("sensitivity", "{tiny}", "--weight", "w_u", "--values", "0.1,abc"),
     ["--values", "'abc' is not a number"]),
    (("sensitivity", "{tiny}", "--weight", "w_u", "--values", "0.1,-1"), ["--values", "> 0"]),
    (("sensitivity", "{tiny}", "--weight", "w_u", "--values", "0"), ["--values", "> 0"]),
    (("sensitivity", "{tiny}", "--weight", "w_u", "--values", "0.1,1e-1"), ["twice"]),
    (("sensitivity", "{tiny}", "--weight", "w_u", "--values", "0.1", "--centre", "optuna"),
     ["--centre", "allowed: thesis, scenario"]),
    (("sensitivity", SINE, "--weight", "w_u", "--values", "0.1"),
     ["mascot sensitivity needs an online_planner scenario (ch. 5), got predefined_path"]),
    (("tune", "{tiny}", "--trials", "0"), ["--trials", ">= 1"]),
    (("tune", "{tiny}", "--storage", "not a url"), ["--storage not a url", "cannot open"]),
    (("tune", "{tiny}", "--storage", "sqlite:////no/such/folder/t.db"), ["--storage"]),
    (("tune", "{tiny}", "--storage", "postgresql://u@localhost/x"), ["--storage"]),
    (("tune", SINE), ["mascot tune needs an online_planner scenario (ch. 5), got predefined_path"]),
]  # fmt: skip


@pytest.mark.parametrize(("args", "words"), BAD, ids=[" ".join(a[2:]) or a[1] for a, _ in BAD])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(mascot, tiny, tmp_path, args, words):
    before = sorted(p.name for p in tmp_path.iterdir())
    proc = mascot(*(a.format(tiny=tiny) for a in args), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), proc.stderr
    for word in words:
        assert word in lines[0]
    assert proc.stdout == "" and "Traceback" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_the_objective_sees_a_loose_swarm():
    """A loose swarm (w_l = 0.006, w_f = 0.014, the best trial of a short `mascot tune` before
    issue 19; the other weights at the thesis' optimum) never lets a pair's footprints part,
    the recovery state stops the leader first: counting parted pairs scored it J_detachment = 0.
    Counting the potential detachments (overlap below `recovery.enter_overlap`) sees it, and
    the thesis' optimum stays cohesive."""
    base = load_scenario(EXPERIMENTS_DIR / "ch5_rect_n3.toml")
    terms = {}
    for name, extra in (("loose", {"w_l": 0.006, "w_f": 0.014}), ("optimum", {})):
        values = {**THESIS_OPTIMUM, **extra}
        sets = [*weight_overrides(values, base.nmpc.weights), "simulation.max_time_s=300"]
        sc = load_scenario(EXPERIMENTS_DIR / "ch5_rect_n3.toml", sets)
        _, metrics = SYSTEM.runner.simulate(sc)
        terms[name] = (metrics, objective_terms(metrics, max_time_s=300))
    loose, optimum = terms["loose"], terms["optimum"]
    assert loose[0]["detachment_events"] == 0  # what the objective counted before
    assert loose[1]["J_detachment"] >= 10 and loose[0]["recovery_entries"] >= 10
    assert optimum[1]["J_detachment"] == 0
