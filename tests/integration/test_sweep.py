"""`mascot sweep` as users run it: the folder it writes, the table and CSV it aggregates,
`--resume`, and the engine errors (bad input of every kind: test_bad_input.py). Runs are
Example 1's microgrid with sensors over one simulated hour at dT = 1 s."""

from __future__ import annotations

import csv
import json
import signal
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from mascot.run import reproduce
from mascot.run.reproduce import StudyIncomplete, reproduce_study
from mascot.run.sweep import load_sweep
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.specs.study import Reproduction, Run

SWEEP = """kind = "sweep"
name = "bits"
description = "sensor resolution"
base = "ch8_example1_day"
seed = 5
seeds = 2
metrics = ["bus_voltage_max_dev_v", "load_estimate_error_a.p95", "time_in_mode_s.mode_2"]

[set]
simulation.duration_s = 3600.0
sensors.enabled = true

[vary]
sensors.bits = [{bits}]
"""


def write_sweep(folder: Path, bits: str = "10, 12") -> Path:
    path = folder / "bits.toml"
    path.write_text(SWEEP.format(bits=bits))
    return path


def test_a_sweep_writes_runs_and_their_mean_and_std(mascot, tmp_path):
    path = write_sweep(tmp_path)
    proc = mascot("sweep", path, "--out", "s", "--jobs", "2", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "s"
    runs = {p.parent.name: json.loads(p.read_text()) for p in out.glob("runs/*/metrics.json")}
    assert sorted(runs) == ["p0_run0", "p0_run1", "p1_run0", "p1_run1"]
    # The seeds: spawned from SeedSequence(5), the same two at both points.
    seeds = [runs[f"p0_run{k}"]["seed"] for k in range(2)]
    assert seeds == [runs[f"p1_run{k}"]["seed"] for k in range(2)] and len(set(seeds)) == 2
    # Each run's resolved scenario rebuilds it: the point's bits, the spawned seed.
    resolved = (out / "runs" / "p1_run0" / "scenario.resolved.toml").read_text()
    assert "bits = 12" in resolved and f"seed = {seeds[0]}" in resolved
    # summary.csv: mean and sample std of the two runs of each point, recomputed here.
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [r["sensors.bits"] for r in rows] == ["10", "12"]
    for p, row in enumerate(rows):
        v = [runs[f"p{p}_run{k}"]["bus_voltage_max_dev_v"] for k in range(2)]
        assert float(row["bus_voltage_max_dev_v_mean"]) == pytest.approx(np.mean(v), rel=1e-12)
        assert float(row["bus_voltage_max_dev_v_std"]) == pytest.approx(np.std(v, ddof=1))
        assert row["runs"] == "2" and row["failed"] == "0"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seeds"] == seeds and summary["failures"] == {}
    mode2 = summary["points"][0]["metrics"]["time_in_mode_s.mode_2"]
    assert mode2["n"] == 2 and mode2["mean"] == pytest.approx(
        np.mean([runs[f"p0_run{k}"]["time_in_mode_s"]["mode_2"] for k in range(2)])
    )
    # The printed table: every metric, a row per point.
    table = proc.stdout
    for key in ("bus_voltage_max_dev_v", "load_estimate_error_a.p95", "sensors.bits"):
        assert key in table
    assert proc.stdout.rstrip().endswith("results in s")


def test_resume_runs_only_what_changed(mascot, tmp_path):
    path = write_sweep(tmp_path)
    assert (
        mascot("sweep", path, "--out", "s", "--quiet", "--jobs", "1", cwd=tmp_path).returncode == 0
    )
    records = tmp_path / "s" / "runs"
    stamp = {p.parent.name: p.stat().st_mtime_ns for p in records.glob("*/metrics.json")}
    proc = mascot("sweep", path, "--out", "s", "--quiet", "--jobs", "1", "--resume", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert {p.parent.name: p.stat().st_mtime_ns for p in records.glob("*/metrics.json")} == stamp
    assert json.loads((tmp_path / "s" / "summary.json").read_text())["reused"] == 4
    write_sweep(tmp_path, "10, 14")  # the second point changes
    assert (
        mascot(
            "sweep", path, "--out", "s", "--quiet", "--jobs", "1", "--resume", cwd=tmp_path
        ).returncode
        == 0
    )
    now = {p.parent.name: p.stat().st_mtime_ns for p in records.glob("*/metrics.json")}
    assert [k for k in sorted(now) if now[k] != stamp[k]] == ["p1_run0", "p1_run1"]
    assert "bits = 14" in (records / "p1_run0" / "scenario.resolved.toml").read_text()


def test_validate_and_list_know_sweeps(mascot, tmp_path):
    proc = mascot("validate", write_sweep(tmp_path), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "2 points x 2 seeds = 4 runs" in proc.stdout
    listing = mascot("list", cwd=tmp_path).stdout
    assert "ch8_sensor_sweep" in listing and "sweep" in listing


def test_the_shipped_sweep_plans_every_point_with_the_same_seeds():
    sweep = load_sweep(EXPERIMENTS_DIR / "ch8_sensor_sweep.toml")
    assert sweep.keys == ["sensors.bits"] and len(sweep.plan) == 4 * len(sweep.points)
    for i, point in enumerate(sweep.points):
        runs = sweep.plan[i * 4 : (i + 1) * 4]
        assert [r.scenario["sensors"]["bits"] for r in runs] == [point["sensors.bits"]] * 4
        assert [r.seed for r in runs] == sweep.seeds


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("command", ["sweep", "reproduce"])
def test_an_unreachable_cluster_is_reported_within_10_s(mascot, tmp_path, command):
    """Exit 2, one line, nothing written (the other engine errors: test_bad_input.py)."""
    pytest.importorskip("distributed")
    target = write_sweep(tmp_path) if command == "sweep" else "ch8"
    address = f"tcp://127.0.0.1:{_closed_port()}"
    t0 = time.perf_counter()
    proc = mascot(command, target, "--out", "s", "--engine", "dask", "--address", address,
                  cwd=tmp_path)  # fmt: skip
    assert time.perf_counter() - t0 < 10
    line = proc.stderr.strip()
    assert proc.returncode == 2 and line.startswith("error:") and "\n" not in line, line
    assert address in line and "Traceback" not in proc.stderr and proc.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == (["bits.toml"] if command == "sweep"
                                                            else [])  # fmt: skip


LONG = """kind = "sweep"
name = "long"
base = "ch8_example1_day"
seeds = 4
[set]
simulation.plant = "converter"
simulation.dt_s = 0.001
simulation.duration_s = 20000.0
simulation.record_every = 1000
output.plots = false
"""  # four runs of about 30 s each


def _children(pid: int) -> list[int]:
    """Live (not zombie) child processes of `pid`, from /proc."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            state, ppid = stat.read_text().rsplit(")", 1)[1].split()[:2]
        except (OSError, IndexError):
            continue
        if int(ppid) == pid and state != "Z":
            found.append(int(stat.parent.name))
    return found


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_an_interrupted_sweep_stops_its_workers_at_once(mascot_argv, cli_env, tmp_path):
    (tmp_path / "long.toml").write_text(LONG)
    (tmp_path / "tmp").mkdir()  # the workers' temporary folders go here
    proc = subprocess.Popen(
        mascot_argv("sweep", "long.toml", "--out", "s", "--jobs", "2"),
        cwd=tmp_path, env={**cli_env, "TMPDIR": str(tmp_path / "tmp")},
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 60
    while len(workers := _children(proc.pid)) < 2:
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr
        time.sleep(0.2)
    time.sleep(1.0)  # both workers in their first run
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 143, err
    assert err.strip().splitlines()[-1] == "interrupted" and "Traceback" not in err
    time.sleep(0.5)
    assert not [w for w in workers if _alive(w)]
    assert list((tmp_path / "tmp").iterdir()) == []
    assert not list((tmp_path / "s").glob("runs/*/metrics.json"))  # none had finished


# ------------------------------------------------------------------ reproduce, failures
def test_a_study_with_a_failed_run_lists_it_and_keeps_the_others(tmp_path, monkeypatch):
    """The failed run is retried by the next call; the finished one is not."""
    day = ("simulation.duration_s=600", "output.plots=false")
    tiny = Reproduction(
        title="tiny",
        runs=lambda quick=False: [Run("a", "ch8_example1_day", day),
                                  Run("b", "ch8_example1_day", (*day, "grid.c_bus_f=0.03"))],
        summarise=lambda results, out: {"labels": list(results)},
        render=lambda s: {"labels": ", ".join(s["labels"])},
    )  # fmt: skip
    monkeypatch.setattr(reproduce, "load_study", lambda name: tiny)
    from mascot.run import pipeline

    real = pipeline.simulate

    def simulate(sc, progress=None):
        if sc.grid.c_bus_f == 0.03 and not ok:
            raise RuntimeError("solver diverged")
        return real(sc, progress)

    monkeypatch.setattr(pipeline, "simulate", simulate)
    ok = False
    out = tmp_path / "study"
    with pytest.raises(StudyIncomplete) as err:
        reproduce_study("tiny", tiny.runs(), out, jobs=1)
    assert err.value.failures == {"b": "RuntimeError: solver diverged"}
    assert "`b`: RuntimeError: solver diverged" in (out / "report.md").read_text()
    assert json.loads((out / "summary.json").read_text())["complete"] is False
    assert (out / "runs" / "a" / "metrics.json").is_file()
    ok = True
    ran = []
    monkeypatch.setattr(reproduce, "run_plan", _spy(reproduce.run_plan, ran))
    report = reproduce_study("tiny", tiny.runs(), out, jobs=1)
    assert report.read_text().strip().endswith("a, b")
    assert ran == [1]  # one run reused (a), b retried


def _spy(run_plan, reused: list[int]):
    def spy(*args, **kwargs):
        result = run_plan(*args, **kwargs)
        reused.append(result.reused)
        return result

    return spy
