"""A sweep file is checked before its work: empty `[vary]` tables and lists, seeds and run
counts above the caps and unknown metric names are refused (exit 2, one line, nothing
written) by `mascot sweep` and `mascot validate` alike; a run that fails during a sweep is
recorded with its varied keys and values. The files are the shipped ch8_sensor_sweep with
one edit; a run it needs is Example 1's day cut to 10 simulated minutes (about a second)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mascot.apps.cli import app
from mascot.errors import ConfigError
from mascot.run import engine, pipeline
from mascot.run.sweep import check_metric_names, load_sweep
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.scenarios.sweep_schema import MAX_RUNS, MAX_SEEDS

SHIPPED = (EXPERIMENTS_DIR / "ch8_sensor_sweep.toml").read_text()
SEEDS = "seeds = 4                    # runs per point"
VARY = "sensors.bits = [10, 12, 14, 16]"
METRIC = '  "consensus_time_s",\n'
FAST = ("--set", "simulation.duration_s=600")  # a run the metric check makes: ~1 s


def edited(folder: Path, *edits: tuple[str, str]) -> Path:
    """The shipped sweep with each (old, new) replaced, written to folder/s.toml."""
    text = SHIPPED
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    path = folder / "s.toml"
    path.write_text(text)
    return path


def values(n: int, first: int = 10) -> str:
    return "[" + ", ".join(str(first + k) for k in range(n)) + "]"


# 1,000 x 10^8 = 10^11 points: counted, never built (building them would hang as seeds = 10^6
# did; the keys are not checked before the count).
HUGE = "\n".join([f"sensors.bits = {values(1000)}", *(f"k{i}.x = {values(10)}" for i in range(8))])


# name -> (edits, words the error line must hold, whether a run is needed to see it)
CASES = {
    "vary-empty": ([(VARY, "")], ("vary:", "empty table", "KEY = [values]"), False),
    "vary-empty-subtable": ([(VARY, "[vary.sensors]")], ("vary.sensors:", "empty table"), False),
    "vary-empty-deep-subtable": (
        [(VARY, f"{VARY}\n[vary.grid.converter]")],
        ("vary.grid.converter:", "empty table"),
        False,
    ),
    "vary-empty-list": ([(VARY, "sensors.bits = []")], ("vary.sensors.bits:", "empty list"), False),
    "vary-value-twice": (
        [(VARY, "sensors.bits = [10, 12, 10]")],
        ("vary.sensors.bits:", "10 is listed twice"),
        False,
    ),
    "vary-table-value-twice": (
        [(VARY, f"{VARY}\nbandwidth.hotspots = [[{{x_m = 1}}], [{{x_m = 1}}]]")],
        ("vary.bandwidth.hotspots:", "listed twice"),
        False,
    ),
    "set-empty-subtable": (
        [(VARY, f"{VARY}\n[set.grid]")],
        ("set.grid:", "an empty table sets nothing"),
        False,
    ),
    "seeds-over-cap": ([(SEEDS, "seeds = 1000000")], ("seeds:", "1,000,000", "10,000"), False),
    "runs-over-cap-by-seeds": (
        [(SEEDS, f"seeds = {MAX_SEEDS}")],
        ("seeds:", "4 points x 10,000 seeds = 40,000 runs", f"{MAX_RUNS:,}"),
        False,
    ),
    "runs-over-cap-by-vary": (
        [(VARY, HUGE)],
        ("vary.sensors.bits:", "= 100,000,000,000 points x 4 seeds", "largest factor (1,000"),
        False,
    ),
    "metric-twice": ([(METRIC, METRIC * 2)], ("metrics:", "consensus_time_s", "twice"), False),
    "metric-seed": ([(METRIC, '  "seed",\n')], ("metrics:", "'seed'", "not one of them"), False),
    "metric-unknown": (
        [(METRIC, f'{METRIC}  "no_such_metric",\n')],
        ("metrics:", "'no_such_metric'", "run p0_run0", "allowed:", "soc_spread_final"),
        True,
    ),
}  # a table, a list, a typo: test_metric_names_are_checked_against_what_the_runs_can_average


@pytest.mark.parametrize("command", ["sweep", "validate"])
@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_sweep_file_is_refused_before_any_run(mascot_here, tmp_path, case, command):
    edits, words, needs_a_run = CASES[case]
    path = edited(tmp_path, *edits)
    args = ("--out", "s") if command == "sweep" else ()
    t0 = time.perf_counter()
    proc = mascot_here(command, path.name, *args, *(FAST if needs_a_run else ()), cwd=tmp_path)
    elapsed = time.perf_counter() - t0
    line = proc.stderr.strip()  # (a progress bar on a pipe leaves a blank line before it)
    assert proc.returncode == 2, proc.stderr + proc.stdout
    assert line.startswith("error:") and "\n" not in line, line
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    for word in words:
        assert word in line, (word, line)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]  # no out folder
    if not needs_a_run:
        assert elapsed < 10, elapsed  # the file alone decides: no plan, no run


def test_an_absent_vary_is_still_the_base_scenario_alone(tmp_path):
    path = edited(tmp_path, ("[vary]                       # the product", "# the product"),
                  (VARY, ""))  # fmt: skip
    sweep = load_sweep(path)
    assert sweep.points == [{}] and len(sweep.plan) == 4


def test_the_caps_are_inclusive(tmp_path):
    """seeds = MAX_SEEDS alone, and points x seeds = MAX_RUNS exactly, pass the size check
    (the refusal that follows comes from planning a point, not from the caps)."""
    for bits in ("[40]", "[40, 12]"):  # 40 is out of range: planning stops at the first run
        path = edited(tmp_path, (SEEDS, f"seeds = {MAX_SEEDS}"), (VARY, f"sensors.bits = {bits}"))
        with pytest.raises(ConfigError, match=r"point sensors\.bits=40 \(run p0_run0\)"):
            load_sweep(path)


# ------------------------------------------------------------ unknown metrics: one run first
@pytest.fixture
def in_process(tmp_path, monkeypatch):
    """Run the CLI in this process (--jobs 1) in tmp_path; returns (invoke, executed labels)."""
    monkeypatch.chdir(tmp_path)
    executed: list[str] = []
    real = engine.execute

    def execute(spec):
        executed.append(spec.label)
        return real(spec)

    monkeypatch.setattr(engine, "execute", execute)

    def invoke(*args: str):
        return CliRunner().invoke(app, [*args, *FAST, "--jobs", "1", "--quiet"]
                                  if args[0] == "sweep" else [*args, *FAST])  # fmt: skip

    return invoke, executed


SMALL = [(SEEDS, "seeds = 2"), (VARY, "sensors.bits = [10, 12]")]


def test_an_unknown_metric_is_refused_after_the_first_run_and_nothing_else(in_process, tmp_path):
    invoke, executed = in_process
    edited(tmp_path, *SMALL, (METRIC, '  "no_such_metric",\n'))
    result = invoke("sweep", "s.toml", "--out", "s")
    assert result.exit_code == 2 and "'no_such_metric'" in result.output, result.output
    assert executed == ["p0_run0"] and not (tmp_path / "s").exists()
    result = invoke("validate", "s.toml")
    assert result.exit_code == 2 and "'no_such_metric'" in result.output, result.output
    assert executed == ["p0_run0", "p0_run0"]


def test_the_first_run_is_recorded_not_run_again_and_a_resume_checks_on_stored_runs(
    in_process, tmp_path
):
    invoke, executed = in_process
    edited(tmp_path, *SMALL)
    result = invoke("sweep", "s.toml", "--out", "s")
    assert result.exit_code == 0, result.output
    assert sorted(executed) == ["p0_run0", "p0_run1", "p1_run0", "p1_run1"]  # each once
    assert (tmp_path / "s" / "runs" / "p0_run0" / "metrics.json").is_file()
    # --resume: the stored runs know the names; nothing runs to refuse an unknown one.
    executed.clear()
    edited(tmp_path, *SMALL, (METRIC, '  "no_such_metric",\n'))
    result = invoke("sweep", "s.toml", "--out", "s", "--resume")
    assert result.exit_code == 2 and "'no_such_metric'" in result.output, result.output
    assert executed == []


def test_validate_says_where_metrics_were_checked_and_exits_1_if_that_run_fails(
    in_process, tmp_path, monkeypatch
):
    invoke, _ = in_process
    edited(tmp_path, *SMALL)
    result = invoke("validate", "s.toml")
    assert result.exit_code == 0, result.output
    assert "2 points x 2 seeds = 4 runs; metrics checked on run p0_run0" in result.output

    def simulate(sc, progress=None):
        raise RuntimeError("solver diverged")

    monkeypatch.setattr(pipeline, "simulate", simulate)
    result = invoke("validate", "s.toml")
    assert result.exit_code == 1, result.output
    (line,) = result.output.strip().splitlines()
    assert line.startswith("error: run p0_run0 failed: sensors.bits=10, seed=")
    assert line.endswith(": RuntimeError: solver diverged (so the metric names are unchecked)")


def test_metric_names_are_checked_against_what_the_runs_can_average():
    record = {"seed": 3, "a_m": 1.0, "ok": True, "t_s": None, "series": [1.0, 2.0]}
    record |= {"protocol": "et", "rendezvous": None, "bytes": {"total": 3, "per": [1]}}
    runs = {"p0_run0": record}
    check_metric_names(["a_m", "ok", "t_s", "bytes.total", "rendezvous.time_s"], runs)
    for name, words in {
        "series": "is a list",
        "protocol": "is a str",
        "bytes": "is a table; give one of its numbers: bytes.total",
        "a": "not in the metrics.json of run p0_run0",
        "a_mm": "(did you mean 'a_m'?)",
        "bytes.per.x": "allowed: a_m, ok, t_s, rendezvous, bytes.total",
    }.items():
        with pytest.raises(ConfigError, match="^metrics: ") as err:
            check_metric_names([name], runs)
        assert words in str(err.value) and "\n" not in str(err.value), str(err.value)


# ------------------------------------------------------------ a run that fails names its point
def test_a_failed_run_names_its_varied_keys_and_values(in_process, tmp_path, monkeypatch):
    invoke, _ = in_process
    edited(tmp_path, *SMALL)
    real = pipeline.simulate

    def simulate(sc, progress=None):
        if sc.sensors.bits == 12:
            raise RuntimeError("solver\n  diverged")
        return real(sc, progress)

    monkeypatch.setattr(pipeline, "simulate", simulate)
    result = invoke("sweep", "s.toml", "--out", "s")
    assert result.exit_code == 1, result.output
    seeds = json.loads((tmp_path / "s" / "summary.json").read_text())["seeds"]
    expected = {
        f"p1_run{k}": f"run p1_run{k} failed: sensors.bits=12, seed={seed}: "
        "RuntimeError: solver diverged"
        for k, seed in enumerate(seeds)
    }
    for label, line in expected.items():
        record = json.loads((tmp_path / "s" / "runs" / label / "error.json").read_text())
        assert record["error"] == line
        assert line in result.output.splitlines()  # the failure list at the end
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert summary["failures"] == expected
    assert (tmp_path / "s" / "runs" / "p0_run0" / "metrics.json").is_file()
