"""The study engine (`mascot.run.engine`): plans, hashes, failure records, resume, aggregation and
the executor checks. Runs are Example 1's microgrid over 10 simulated minutes at dT = 1 s
(milliseconds each once numba has compiled the loop)."""

from __future__ import annotations

import json
import math
import pickle
import shutil
import socket
import threading
import time

import pytest
from numpy.random import SeedSequence

from mascot.errors import ConfigError
from mascot.run import engine, pipeline
from mascot.run.aggregate import Stat, aggregate, csv_text, numeric_scalars
from mascot.run.engine import Tally, run_plan
from mascot.run.executors import open_executor
from mascot.run.scenarios import load_scenario, parse_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.seeds import child_seeds
from mascot.specs.plan import RunSpec, product_points

DAY = EXPERIMENTS_DIR / "ch8_example1_day.toml"
SHORT = ["simulation.duration_s=600", "output.plots=false"]


def spec(label: str, *sets: str, keep_folder: bool = False) -> RunSpec:
    sc = load_scenario(DAY, [*SHORT, *sets])
    return RunSpec.from_scenario(label, sc, keep_folder=keep_folder)


BROKEN = RunSpec("broken", {"kind": "microgrid", "simulation": {"dt_s": -1.0}}, 0)


# ------------------------------------------------------------------------------ plan
def test_child_seeds_are_the_children_of_the_seed_sequence():
    """Child i of SeedSequence(root) is the sequence with spawn key (i,): built here from
    that definition, not by calling spawn()."""
    expected = [int(SeedSequence(42, spawn_key=(i,)).generate_state(1)[0]) for i in range(4)]
    assert child_seeds(42, 4) == expected
    assert len(set(expected)) == 4 and all(0 <= s < 2**32 for s in expected)
    assert child_seeds(42, 2) == expected[:2]  # more seeds keep the first ones (resume)
    assert child_seeds(43, 4) != expected


def test_points_are_the_product_of_the_values_first_key_slowest():
    points = product_points({"a.x": [1, 2], "b": ["u", "v", "w"]})
    assert points == [{"a.x": a, "b": b} for a in (1, 2) for b in ("u", "v", "w")]
    assert product_points({}) == [{}]  # nothing varied: one point (seeds only)


def test_the_hash_is_the_resolved_scenario_and_stable():
    sc = load_scenario(DAY, SHORT)
    a, b = RunSpec.from_scenario("a", sc), spec("b")
    assert a.sha256 == b.sha256 == pipeline.scenario_sha256(sc)  # no data files
    assert pickle.loads(pickle.dumps(a)).sha256 == a.sha256  # what a worker sees
    assert parse_scenario(a.scenario) == sc  # the dict rebuilds the scenario


@pytest.mark.parametrize(
    "change",
    ["seed=1", "simulation.duration_s=601", "grid.batteries.soc0=[0.9, 0.5, 0.7, 0.8, 0.61]",
     "sensors.enabled=true", 'name="other"'],
)  # fmt: skip
def test_the_hash_changes_with_any_key(change):
    assert spec("a", change).sha256 != spec("a").sha256


def test_a_data_file_travels_with_the_spec(tmp_path):
    """A worker on another machine has no such path: the spec carries the CSV's contents, and
    a changed CSV is a different run."""
    for name in ("ch8_example3_converter.toml", "profiles/ch8_example3.csv"):
        (tmp_path / name).parent.mkdir(exist_ok=True)
        shutil.copy(EXPERIMENTS_DIR / name, tmp_path / name)
    sc = load_scenario(tmp_path / "ch8_example3_converter.toml", ["output.plots=false"])
    s = RunSpec.from_scenario("ex3", sc)
    assert s.data_files == {"profiles.file": (tmp_path / "profiles/ch8_example3.csv").read_text()}
    expected = pipeline.simulate(sc).metrics
    shutil.rmtree(tmp_path / "profiles")  # not on the "worker"
    assert engine.execute(s) == {"metrics": expected, "files": {}}
    edited = RunSpec(s.label, s.scenario, s.seed, data_files={"profiles.file": "time_s\n"})
    assert edited.sha256 != s.sha256


# ---------------------------------------------------------------------------- engine
def test_a_failing_run_is_recorded_and_the_others_finish(tmp_path):
    plan = [spec("a"), BROKEN, spec("b", "seed=1")]
    tallies: list[Tally] = []
    result = run_plan(plan, tmp_path / "s", kind="sweep", progress=tallies.append)
    assert list(result.metrics) == ["a", "b"]
    assert list(result.failures) == ["broken"]
    assert "simulation.dt_s" in result.failures["broken"]  # the key, in one line
    runs = tmp_path / "s" / "runs"
    record = json.loads((runs / "broken" / "error.json").read_text())
    assert record["error"] == result.failures["broken"]
    assert not (runs / "broken" / "metrics.json").exists()
    assert (runs / "a" / "metrics.json").is_file() and (runs / "b" / "metrics.json").is_file()
    assert [t.done for t in tallies] == [0, 1, 2, 3] and tallies[-1].failed == 1


def test_an_exception_in_the_simulation_is_one_line_with_its_type(tmp_path, monkeypatch):
    real = pipeline.simulate

    def simulate(sc, progress=None):
        if sc.seed == 1:
            raise ZeroDivisionError("float division\nby zero")
        return real(sc, progress)

    monkeypatch.setattr(pipeline, "simulate", simulate)
    result = run_plan([spec("a"), spec("b", "seed=1")], tmp_path, kind="sweep")
    assert result.failures == {"b": "ZeroDivisionError: float division by zero"}
    assert list(result.metrics) == ["a"]


@pytest.fixture
def counted(monkeypatch) -> list[str]:
    """Labels of the runs actually executed."""
    ran: list[str] = []
    real = engine.execute

    def execute(s: RunSpec) -> dict:
        ran.append(s.label)
        return real(s)

    monkeypatch.setattr(engine, "execute", execute)
    return ran


def test_resume_skips_finished_runs_by_hash(tmp_path, counted):
    out = tmp_path / "s"
    plan = [spec("a"), spec("b", "seed=1"), BROKEN]
    first = run_plan(plan, out, kind="sweep")
    assert counted == ["a", "b", "broken"]
    counted.clear()
    again = run_plan(plan, out, kind="sweep")  # finished runs are not run again ...
    assert counted == ["broken"] and again.reused == 2  # ... failed ones are
    assert again.metrics == first.metrics
    counted.clear()
    changed = [spec("a"), spec("b", "seed=2")]
    run_plan(changed, out, kind="sweep")
    assert counted == ["b"]  # only the run whose scenario changed
    counted.clear()
    run_plan(changed, out, kind="sweep", resume=False)
    assert counted == ["a", "b"]
    counted.clear()
    moved = [spec("b", "seed=2"), spec("c")]  # the same runs under other labels
    assert run_plan(moved, out, kind="sweep").reused == 2 and counted == []
    assert json.loads((out / "runs" / "c" / "metrics.json").read_text())["seed"] == 0


def test_a_kept_folder_is_a_run_folder_written_by_the_study(tmp_path):
    out = tmp_path / "s"
    s = spec("day", "output.plots=true", keep_folder=True)
    result = run_plan([s], out, kind="reproduction")
    folder = out / "day"
    assert {"metrics.json", "trace.npz", "scenario.resolved.toml", "soc.png"} <= {
        p.name for p in folder.iterdir()
    }
    scenario, trace = pipeline.read_run(folder)
    assert pipeline.scenario_sha256(scenario) == s.sha256
    assert json.loads((folder / "metrics.json").read_text()) == result.metrics["day"]
    assert json.loads((folder / ".mascot-run").read_text())["kind"] == "run"
    assert trace.soc.shape[1] == 5


def test_the_local_pool_gives_the_numbers_of_one_process(tmp_path):
    plan = [spec("a"), spec("b", "sensors.enabled=true"), spec("c", "sensors.enabled=true",
                                                              "seed=3")]  # fmt: skip
    alone = run_plan(plan, tmp_path / "one", kind="sweep")
    with open_executor("local", jobs=2) as pool:
        assert pool is not None
        pooled = run_plan(plan, tmp_path / "two", kind="sweep", executor=pool)
    assert pooled.metrics == alone.metrics and not pooled.failures


def test_a_folder_of_the_user_is_refused_before_any_run(tmp_path, counted):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("x")
    with pytest.raises(ConfigError, match="did not write"):
        run_plan([spec("a")], tmp_path / "mine", kind="sweep")
    assert counted == [] and sorted(p.name for p in (tmp_path / "mine").iterdir()) == ["notes.txt"]


def test_labels_must_name_distinct_folders(tmp_path):
    for labels in (["a", "a"], ["a/b"], [".."]):
        with pytest.raises(ValueError, match="label"):
            run_plan([spec(x) for x in labels], tmp_path, kind="sweep")


def test_rate_and_eta_count_only_runs_done_here():
    t = Tally(total=10, done=4, failed=1, reused=2, elapsed_s=4.0)
    assert t.rate_per_s == 0.5  # 2 runs in 4 s (the 2 reused took no time)
    assert t.eta_s == 12.0  # 6 runs left at 0.5 runs/s
    assert Tally(total=3, done=1, reused=1, elapsed_s=1.0).eta_s is None


# ------------------------------------------------------------------------- aggregate
def test_numeric_scalars_flatten_and_keep_only_finite_numbers():
    metrics = {"seed": 7, "a_m": 1.5, "ok": True, "n": 3, "name": "x", "none": None,
               "list": [1.0, 2.0], "nan": math.nan, "inf": math.inf,
               "t": {"mode_1": 2.0, "deep": {"x": 0}}}  # fmt: skip
    assert numeric_scalars(metrics) == {
        "a_m": 1.5, "ok": 1.0, "n": 3.0, "t.mode_1": 2.0, "t.deep.x": 0.0
    }  # fmt: skip


def test_mean_and_std_per_point_by_hand():
    metrics = {
        "p0_0": {"x": 1.0, "y": {"z": 5.0}},
        "p0_1": {"x": 2.0, "y": {"z": None}},
        "p0_2": {"x": 4.0, "y": {"z": 7.0}},
        "p1_0": {"x": 10.0, "y": {"z": 1.0}},
    }
    points = [({"k": 0.5}, ["p0_0", "p0_1", "p0_2"]), ({"k": 0.7}, ["p1_0", "p1_1"])]
    rows, missing = aggregate(points, metrics, {"p1_1": "boom"}, ["x", "y.z", "w"])
    assert missing == ["w"]
    # x at k = 0.5: mean (1 + 2 + 4) / 3 = 7/3; deviations -4/3, -1/3, 5/3, squares sum 42/9,
    # over n - 1 = 2: 7/3, so std = sqrt(7/3).
    assert rows[0].stats["x"] == Stat(pytest.approx(7 / 3), pytest.approx(math.sqrt(7 / 3)), 3)
    assert rows[0].stats["y.z"] == Stat(6.0, pytest.approx(math.sqrt(2.0)), 2)  # one null
    assert rows[1].stats["x"] == Stat(10.0, None, 1)  # one finished run: no std
    assert rows[1].failed == ["p1_1"] and rows[0].failed == []
    lines = csv_text(rows, ["k"]).splitlines()
    assert lines[0] == "k,runs,failed,x_mean,x_std,x_n,y.z_mean,y.z_std,y.z_n"
    assert lines[2] == "0.7,2,1,10.0,,1,1.0,,1"
    k, runs, failed, x_mean, x_std, *_ = lines[1].split(",")
    assert (k, runs, failed) == ("0.5", "3", "0")
    assert float(x_mean) == pytest.approx(7 / 3) and float(x_std) == pytest.approx(1.5275, 1e-4)


# ------------------------------------------------------------------------- executors
@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"engine": "spark"}, "--engine: 'spark' is not an engine"),
        ({"jobs": 0}, "--jobs"),
        ({"jobs": True}, "--jobs"),
        ({"address": "tcp://127.0.0.1:8786"}, "--address: only with --engine dask"),
        ({"engine": "dask"}, "needs --address"),
        ({"engine": "dask", "address": "127.0.0.1:8786"}, "expected tcp://HOST:PORT"),
        ({"engine": "dask", "address": "tcp://host"}, "expected tcp://HOST:PORT"),
        ({"engine": "dask", "address": "tcp://host:port"}, "expected tcp://HOST:PORT"),
    ],
)
def test_bad_engine_choices_are_config_errors(kwargs, words):
    if kwargs.get("engine") == "dask" and "address" in kwargs:
        pytest.importorskip("distributed")
    with pytest.raises(ConfigError) as err:
        with open_executor(**kwargs):
            pytest.fail("opened")
    assert words in str(err.value) and "\n" not in str(err.value)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_closed_port_is_refused_at_once():
    pytest.importorskip("distributed")
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="no Dask scheduler answers"):
        with open_executor("dask", address=f"tcp://127.0.0.1:{_free_port()}"):
            pass
    assert time.perf_counter() - t0 < 2


def test_a_port_that_never_answers_is_given_up_within_10_s():
    """Something listens (accepts the connection) but never speaks: no scheduler."""
    pytest.importorskip("distributed")
    server = socket.create_server(("127.0.0.1", 0))
    accepted = []
    thread = threading.Thread(target=lambda: accepted.append(server.accept()), daemon=True)
    thread.start()
    t0 = time.perf_counter()
    try:
        with pytest.raises(ConfigError, match="not a Dask scheduler"):
            with open_executor("dask", address=f"tcp://127.0.0.1:{server.getsockname()[1]}"):
                pass
        assert time.perf_counter() - t0 < 10
    finally:
        server.close()
        for conn, _ in accepted:
            conn.close()
