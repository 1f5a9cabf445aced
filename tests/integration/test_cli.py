"""The `mascot` command line as users see it: exit codes, one-line errors, output folders.

Bad input must exit 2 with one line on stderr naming the key, no traceback and no output
folder (not even the hidden `.run.*` staging folder). Good input writes metrics.json,
trace.npz, scenario.resolved.toml (which rebuilds the run) and the plots; the same scenario
and seed give the same numbers apart from wall-clock timings.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

from mascot.apps.cli import app
from mascot.errors import ConfigError
from mascot.metrics.coverage import TIMING_KEYS
from mascot.run.scenarios import load_scenario
from mascot.scenarios.loading import apply_overrides, read_toml

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
SCENARIO = EXPERIMENTS / "ch4_sine_n5.toml"
SHIPPED = sorted(EXPERIMENTS.glob("*.toml"))

PLOTS = (
    "trajectories_3d.png",
    "coverage_2d.png",
    "altitude_error.png",
    "xy_coordinates.png",
    "fov_snapshots.png",
    "min_distance.png",
)
METRIC_KEYS = (
    "covered_area_m2",
    "efficiency_eta",
    "time_in_recovery_s",
    "mission_time_s",
    "altitude_rmse_m",
    "min_distance_m",
    "detachment_events",
    "solver_failures",
    "solve_ms_median",
    "solve_ms_p95",
)
SHORT = ("--set", "simulation.max_time_s=10", "--set", "swarm.n_agents=3")


def _sets(*items: str) -> list[str]:
    return [arg for item in items for arg in ("--set", item)]


def _one_error_line(proc: subprocess.CompletedProcess[str]) -> str:
    """Assert exit 2, nothing on stdout, exactly one `error:` line on stderr; return it."""
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert proc.stdout.strip() == ""
    line = proc.stderr.strip()
    assert line, "no error message"
    assert "\n" not in line, f"more than one line:\n{line}"
    assert line.startswith("error:"), line
    return line


# --------------------------------------------------------------------------- commands
# Bad input of every command: tests/integration/test_bad_input.py.


def test_shipped_scenarios_exist():
    assert SCENARIO in SHIPPED
    assert len(SHIPPED) >= 9


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_validate_every_shipped_scenario(path):
    result = CliRunner().invoke(app, ["validate", str(path)])
    assert result.exit_code == 0, result.output
    assert "valid" in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)


def test_validate_shipped_subprocess(mascot, tmp_path):
    proc = mascot("validate", SCENARIO, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "valid" in proc.stdout and "N = 5" in proc.stdout
    assert proc.stderr == ""


def test_list_names_and_describes_every_shipped_scenario_at_80_columns(mascot, cli_env, tmp_path):
    proc = subprocess.run(
        [str(Path(sys.executable).parent / "mascot"), "list"],
        cwd=tmp_path, env={**cli_env, "COLUMNS": "80"}, capture_output=True, text=True,
        check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert max(len(line) for line in lines) <= 80
    text = " ".join(proc.stdout.split())
    for path in SHIPPED:
        assert any(path.stem in line for line in lines), path.stem  # never cut
        assert "kind" not in path.stem
    # Every description is there, perhaps wrapped over several lines of its cell.
    words = "".join(c for c in text if c not in "│┃┏┓┗┛━─┡┩└┘╇┼┬┴")
    assert "Example 3" in words and "Figs." in words


def test_a_shipped_name_runs_as_its_file(mascot, tmp_path):
    proc = mascot("run", "ch4_sine_n5", "--no-plots", "--quiet", *SHORT, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "out" / "ch4_sine_n5"
    assert proc.stdout.strip() == f"results in {Path('out') / 'ch4_sine_n5'}"
    assert json.loads((out / "metrics.json").read_text())["scenario"] == "ch4_sine_n5"
    assert mascot("validate", "ch7_vs_ch4_n9", cwd=tmp_path).returncode == 0


def test_help_shows_every_default(mascot, tmp_path):
    proc = mascot("run", "--help", cwd=tmp_path)
    assert proc.returncode == 0
    text = " ".join(proc.stdout.split())
    assert "out/NAME" in text  # not swallowed as markup
    help_ = mascot("reproduce", "--help", cwd=tmp_path).stdout
    assert "default: 2" in " ".join(help_.split())  # --jobs
    from mascot.run.registry import STUDIES

    for study in STUDIES:
        assert study in help_


def test_summary_has_units_full_keys_and_dashes(mascot, cli_env, tmp_path):
    proc = subprocess.run(
        [str(Path(sys.executable).parent / "mascot"), "run", str(SCENARIO), "--no-plots",
         "--out", str(tmp_path / "s"), *SHORT],
        cwd=tmp_path, env={**cli_env, "COLUMNS": "80"}, capture_output=True, text=True,
        check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    rows = {}
    for line in proc.stdout.splitlines():
        cells = [c.strip() for c in line.strip("│ ").split("│")]
        if len(cells) == 3 and cells[0]:
            rows[cells[0]] = cells[1:]
    metrics = json.loads((tmp_path / "s" / "metrics.json").read_text())
    assert rows["covered_area_m2"] == [f"{metrics['covered_area_m2']:.1f}", "m²"]
    assert rows["solve_ms_median"][1] == "ms" and rows["mission_time_s"] == ["10.00", "s"]
    assert rows["bytes_sent.total"] == [str(metrics["bytes_sent"]["total"]), "B"]
    assert rows["traffic_kbps.total"][1] == "kbit/s"
    assert rows["altitude_rmse_after_transient_m.overall"] == ["-", "m"]  # null: a 10 s run
    assert "altitude_rmse_after_transient_m.transient_s" in rows  # the longest key, whole
    assert proc.stdout.rstrip().endswith(f"results in {tmp_path / 's'}")


def test_a_time_series_is_summarised_not_printed():
    """A ch. 5 run's coverage_series has a value per second: the table shows its length and
    ends; a per-agent list (at most 20 agents) is shown whole."""
    from mascot.apps.cli import shown

    assert shown([float(k) for k in range(600)]) == "600 values, 0 ... 599.0 (metrics.json)"
    assert shown([1.5] * 20) == "[" + ", ".join(["1.500"] * 20) + "]"


def test_cliruner_bad_input_matches_subprocess():
    result = CliRunner().invoke(app, ["validate", str(SCENARIO), "--set", "nmpc.npp=3"])
    assert result.exit_code == 2
    assert "nmpc.npp" in result.output
    assert "Traceback" not in result.output


def test_error_message_with_markup_characters(mascot, tmp_path):
    proc = mascot("validate", SCENARIO, "--set", "seed=[/]", cwd=tmp_path)
    line = _one_error_line(proc)
    assert "seed" in line and "[/]" in line


# --------------------------------------------------------------------------- good runs


@pytest.fixture(scope="module")
def plotted_run(mascot, tmp_path_factory):
    """One short run with plots (the only one: the plots dominate a short run's time)."""
    base = tmp_path_factory.mktemp("plotted")
    out = base / "ok"
    proc = mascot(
        "run",
        SCENARIO,
        "--out",
        out,
        "--quiet",
        "--set",
        "simulation.max_time_s=8",
        "--set",
        "swarm.n_agents=3",
        cwd=base,
    )
    return proc, out


def test_run_succeeds_quietly(plotted_run):
    proc, out = plotted_run
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout == f"results in {out}\n"  # --quiet: only where the results are
    assert out.is_dir()
    assert not list(out.parent.glob(".ok.*")), "staging folder left behind"


def test_run_writes_metrics(plotted_run):
    _, out = plotted_run
    metrics = json.loads((out / "metrics.json").read_text())
    missing = [key for key in METRIC_KEYS if key not in metrics]
    assert not missing, missing
    assert metrics["n_agents"] == 3
    assert metrics["seed"] == 0
    assert metrics["mission_time_s"] == pytest.approx(8.0)
    assert metrics["covered_area_m2"] > 0
    assert 0 < metrics["efficiency_eta"] <= 1
    assert metrics["solver_failures"] == 0
    assert metrics["min_distance_m"] > 0
    for key in TIMING_KEYS:
        assert metrics[key] >= 0


def test_metrics_json_is_strict_json(plotted_run):
    _, out = plotted_run

    def reject(constant: str) -> None:
        raise ValueError(f"non-JSON constant {constant}")

    json.loads((out / "metrics.json").read_text(), parse_constant=reject)


def test_run_writes_trace(plotted_run):
    _, out = plotted_run
    with np.load(out / "trace.npz", allow_pickle=False) as trace:
        assert trace["positions"].shape == (81, 3, 3)
        assert trace["time"][-1] == pytest.approx(8.0)
        assert np.isfinite(trace["positions"]).all()


def test_run_writes_plots(plotted_run):
    _, out = plotted_run
    for name in PLOTS:
        data = (out / name).read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n"), name
    assert not (out / "mission.gif").exists()


def test_resolved_scenario_validates_and_reloads(plotted_run, mascot):
    _, out = plotted_run
    resolved = out / "scenario.resolved.toml"
    proc = mascot("validate", resolved, cwd=out.parent)
    assert proc.returncode == 0, proc.stderr
    overrides = ["simulation.max_time_s=8", "swarm.n_agents=3"]
    assert load_scenario(resolved) == load_scenario(SCENARIO, overrides)
    assert load_scenario(resolved) != load_scenario(SCENARIO)


def test_run_json_prints_metrics(mascot, tmp_path):
    proc = mascot(
        "run",
        SCENARIO,
        "--out",
        tmp_path / "j",
        "--no-plots",
        "--json",
        "--set",
        "simulation.max_time_s=3",
        "--set",
        "swarm.n_agents=2",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    printed = json.loads(proc.stdout)
    written = json.loads((tmp_path / "j" / "metrics.json").read_text())
    assert printed["covered_area_m2"] == pytest.approx(written["covered_area_m2"])
    assert not list((tmp_path / "j").glob("*.png"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["j"]


# --------------------------------------------------------------------------- determinism


@pytest.fixture(scope="module")
def seeded_runs(mascot_argv, cli_env, tmp_path_factory):
    """Three short runs started together: seed 0 twice, seed 1 once."""
    base = tmp_path_factory.mktemp("seeds")
    runs = {"a": "seed=0", "b": "seed=0", "c": "seed=1"}
    procs = {
        name: subprocess.Popen(
            mascot_argv(
                "run",
                SCENARIO,
                "--out",
                base / name,
                "--quiet",
                "--no-plots",
                *SHORT,
                "--set",
                seed,
            ),
            cwd=base,
            env=cli_env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for name, seed in runs.items()
    }
    for name, proc in procs.items():
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, f"run {name}: {err}"
    return {name: base / name for name in runs}


def _metrics(folder: Path) -> dict:
    return json.loads((folder / "metrics.json").read_text())


def test_same_seed_same_metrics(seeded_runs):
    a, b = _metrics(seeded_runs["a"]), _metrics(seeded_runs["b"])
    assert a.keys() == b.keys()
    for key in TIMING_KEYS:
        assert key in a
    strip = [key for key in a if key not in TIMING_KEYS]
    # json.dumps compares NaN == NaN and floats bit for bit (repr round-trips).
    for key in strip:
        assert json.dumps(a[key], sort_keys=True) == json.dumps(b[key], sort_keys=True), key


def test_same_seed_same_trace(seeded_runs):
    with (
        np.load(seeded_runs["a"] / "trace.npz", allow_pickle=False) as a,
        np.load(seeded_runs["b"] / "trace.npz", allow_pickle=False) as b,
    ):
        assert sorted(a.files) == sorted(b.files)
        assert "solve_ms" in a.files
        for name in a.files:
            if name == "solve_ms":
                assert a[name].shape == b[name].shape
                continue
            x, y = a[name], b[name]
            assert x.dtype == y.dtype and x.shape == y.shape, name
            assert x.tobytes() == y.tobytes(), f"trace array {name!r} differs"


def test_same_seed_same_resolved_scenario(seeded_runs):
    a = (seeded_runs["a"] / "scenario.resolved.toml").read_text()
    assert a == (seeded_runs["b"] / "scenario.resolved.toml").read_text()


def test_other_seed_changes_coverage(seeded_runs):
    a, c = _metrics(seeded_runs["a"]), _metrics(seeded_runs["c"])
    assert (a["seed"], c["seed"]) == (0, 1)
    assert not math.isclose(a["covered_area_m2"], c["covered_area_m2"], rel_tol=1e-9)
    with (
        np.load(seeded_runs["a"] / "trace.npz", allow_pickle=False) as ta,
        np.load(seeded_runs["c"] / "trace.npz", allow_pickle=False) as tc,
    ):
        assert not np.array_equal(ta["bandwidth_grid"], tc["bandwidth_grid"])
        assert not np.array_equal(ta["z_ref"], tc["z_ref"])


# --------------------------------------------------------------------------- --set parsing


BASE = {"seed": 0, "swarm": {"n_agents": 5}, "grid": {"x": [0, 1, 2]}, "name": "base"}


@pytest.mark.parametrize(
    ("item", "key", "value"),
    [
        ("seed=3", "seed", 3),
        ("seed=-3", "seed", -3),
        ("seed=+7", "seed", 7),
        ("seed=1_000", "seed", 1000),
        ("x=0.5", "x", 0.5),
        ("x=-1e-3", "x", -1e-3),
        ("x=2.", "x", "2."),  # not TOML: kept as the bare string (pydantic rejects it later)
        ("flag=true", "flag", True),
        ("flag=false", "flag", False),
        ('name="six"', "name", "six"),
        ("name='single'", "name", "single"),
        ("name=six", "name", "six"),
        ("name=True", "name", "True"),  # TOML bools are lower case
        ("name=", "name", ""),
        ('name="a=b"', "name", "a=b"),
        ("x=[1,2]", "x", [1, 2]),
        ("x=[[0.0, 1.5], [2, 3]]", "x", [[0.0, 1.5], [2, 3]]),
        ('x=["a", "b"]', "x", ["a", "b"]),
        ("x=[]", "x", []),
        ("x={a = 1, b = 'c'}", "x", {"a": 1, "b": "c"}),
        ("  seed  =  4  ", "seed", 4),
    ],
)
def test_override_values(item, key, value):
    result = apply_overrides(BASE, [item])
    assert result[key] == value
    assert type(result[key]) is type(value)


@pytest.mark.parametrize(
    ("item", "words"),
    [
        ("name=a=b", "second '='"),  # one assignment per --set: quote a string with '='
        ("swarm.n_agents=3\nnmpc.np=0", "line break"),  # TOML would drop the second line
        ("swarm n_agents=3", "dotted key"),
    ],
)
def test_an_override_is_one_assignment(item, words):
    with pytest.raises(ConfigError, match=re.escape(words)):
        apply_overrides(BASE, [item])


def test_override_nested_existing_and_new():
    result = apply_overrides(BASE, ["swarm.n_agents=6", "grid.x=[1,2]", "a.b.c=1", "a.b.d=2"])
    assert result["swarm"] == {"n_agents": 6}
    assert result["grid"] == {"x": [1, 2]}
    assert result["a"] == {"b": {"c": 1, "d": 2}}
    assert result["seed"] == 0 and result["name"] == "base"


def test_override_later_wins():
    assert apply_overrides(BASE, ["seed=1", "seed=2"])["seed"] == 2


def test_override_replaces_a_table_with_a_value():
    # Replacing a whole table by a scalar is allowed here; the schema rejects it later.
    assert apply_overrides(BASE, ["swarm=3"])["swarm"] == 3


def test_override_does_not_mutate_input():
    data = {"swarm": {"n_agents": 5}, "grid": {"x": [0, 1]}, "rows": [[1, 2]]}
    snapshot = json.dumps(data, sort_keys=True)
    result = apply_overrides(data, ["swarm.n_agents=6", "grid.y=1", "new.key=1", "seed=9"])
    assert json.dumps(data, sort_keys=True) == snapshot
    result["grid"]["x"].append(99)
    result["rows"][0].append(3)
    assert data["grid"]["x"] == [0, 1] and data["rows"] == [[1, 2]]


def test_override_empty_list_copies():
    data = {"swarm": {"n_agents": 5}}
    result = apply_overrides(data, [])
    assert result == data
    assert result is not data and result["swarm"] is not data["swarm"]


@pytest.mark.parametrize("item", ["nmpc", "=1", " =1", "a..b=1", ".a=1", "a.=1", ""])
def test_override_malformed(item):
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        apply_overrides(BASE, [item])


def test_override_into_a_value():
    with pytest.raises(ConfigError, match="'seed' is a value, not a table"):
        apply_overrides(BASE, ["seed.x=1"])


@given(st.integers(min_value=-(2**63), max_value=2**63 - 1))
def test_override_integers_round_trip(n):
    assert apply_overrides({}, [f"a.b={n}"]) == {"a": {"b": n}}


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_override_floats_round_trip(x):
    assert apply_overrides({}, [f"v={x!r}"])["v"] == x


@given(
    st.text(
        alphabet=st.characters(codec="ascii", exclude_characters='"\\\n\r\t\x7f'), max_size=20
    ).filter(lambda s: all(c.isprintable() for c in s))
)
def test_override_quoted_strings_round_trip(s):
    assert apply_overrides({}, [f'v="{s}"'])["v"] == s


def test_the_first_microgrid_run_says_it_compiles(mascot_argv, cli_env, tmp_path):
    """With an empty numba cache the run warns that it compiles the loop once; the second
    run, with the loop cached, says nothing of it."""
    env = {**cli_env, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    argv = mascot_argv(
        "run", "ch8_example1_day", "--no-plots", "--set", "simulation.duration_s=60",
        "--out", tmp_path / "mg",
    )  # fmt: skip
    first = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    assert "compiling it once" in first.stderr
    again = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert "compiling" not in again.stderr


def test_a_data_file_given_with_set_is_the_current_directorys(mascot_here, tmp_path):
    """`--set profiles.file=...` on a shipped scenario names a file where the user is, not
    beside the shipped file; in the scenario file itself it stays relative to that file."""
    (tmp_path / "day.csv").write_text("time_s,demand_a,pv1,pv2,wind\n0,10,0,0,1\n86400,12,0,0,1\n")
    sets = ["--set", 'profiles.source="file"', "--set", 'profiles.file="day.csv"']
    proc = mascot_here("validate", "ch8_example1_day", *sets, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    proc = mascot_here("validate", "ch8_example1_day", *sets, cwd=elsewhere)
    assert proc.returncode == 2 and str(elsewhere / "day.csv") in proc.stderr
    data = read_toml(EXPERIMENTS / "ch8_example1_day.toml")
    data["profiles"] |= {"source": "file", "file": "../day.csv"}
    scenario = tmp_path / "sub" / "day.toml"
    scenario.parent.mkdir()
    scenario.write_text(tomli_w.dumps(data))
    proc = mascot_here("validate", scenario, cwd=elsewhere)
    assert proc.returncode == 0, proc.stderr
