"""`mascot run --out`: nothing of the user's is deleted, refusals come before the simulation,
and SIGINT / SIGTERM leave no staging folder behind."""

import signal
import subprocess
import time
from pathlib import Path

import pytest

from mascot.scenarios.files import EXPERIMENTS_DIR

SCENARIO = EXPERIMENTS_DIR / "ch4_sine_n5.toml"
SHORT = ["--no-plots", "--quiet", "--set", "simulation.max_time_s=2", "--set", "swarm.n_agents=2"]
# A 1,500 s mission at 0.1 m/s: far from its end when the signal comes, even on a fast machine
# (at 0.7 m/s, 7 s of work locally, one CI run had finished and swapped its folder in by 4 s).
LONG = ["--set", "swarm.n_agents=6", "--set", "path.speed_mps=0.1",
        "--set", "simulation.max_time_s=3000"]  # fmt: skip


def tree(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")}


def test_a_user_folder_is_refused_and_left_as_it_was(mascot, tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    (data / "field_notes.txt").write_text("mine")
    proc = mascot("run", SCENARIO, "--out", data, *SHORT, cwd=tmp_path)
    assert (
        proc.returncode == 2 and "field_notes.txt" in proc.stderr and "--overwrite" in proc.stderr
    )
    assert tree(tmp_path) == {"data", "data/field_notes.txt"}
    proc = mascot("run", SCENARIO, "--out", data, *SHORT, "--overwrite", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert {".mascot-run", "metrics.json", "trace.npz"} <= tree(data)
    assert "field_notes.txt" not in tree(data)


def test_a_run_folder_is_replaced_but_not_one_with_added_files(mascot, tmp_path):
    out = tmp_path / "run"
    assert mascot("run", SCENARIO, "--out", out, *SHORT, cwd=tmp_path).returncode == 0
    assert mascot("run", SCENARIO, "--out", out, *SHORT, cwd=tmp_path).returncode == 0
    (out / "my_analysis.py").write_text("print(1)")
    proc = mascot("run", SCENARIO, "--out", out, *SHORT, cwd=tmp_path)
    assert proc.returncode == 2 and "my_analysis.py" in proc.stderr
    assert (out / "my_analysis.py").read_text() == "print(1)"


@pytest.mark.parametrize("target", [".", "..", "HOME", "/"])
def test_protected_folders_are_refused_even_with_overwrite(mascot_argv, cli_env, tmp_path, target):
    home = tmp_path / "home"
    work = home / "work"
    work.mkdir(parents=True)
    (work / "keep.txt").write_text("x")
    out = str(home) if target == "HOME" else target
    proc = subprocess.run(
        mascot_argv("run", SCENARIO, "--out", out, *SHORT, "--overwrite"),
        cwd=work,
        env={**cli_env, "HOME": str(home)},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2, proc.stderr
    assert "never replaces" in proc.stderr and "Traceback" not in proc.stderr
    assert tree(home) == {"work", "work/keep.txt"}


def test_a_bad_out_is_refused_before_the_simulation(mascot, tmp_path):
    """A whole 900 s mission would take seconds: the refusal comes at once."""
    (tmp_path / "file.txt").write_text("x")
    for out, words in ((tmp_path / "file.txt", "is a file"),
                       (tmp_path / "file.txt" / "run", "lies under")):  # fmt: skip
        t0 = time.perf_counter()
        proc = mascot("run", SCENARIO, "--out", out, "--quiet", cwd=tmp_path)
        assert proc.returncode == 2 and words in proc.stderr, proc.stderr
        assert time.perf_counter() - t0 < 20
    assert tree(tmp_path) == {"file.txt"}


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_leaves_the_old_folder_and_no_staging(
    mascot, mascot_argv, cli_env, tmp_path, sig, code
):
    out = tmp_path / "run"
    assert mascot("run", SCENARIO, "--out", out, *SHORT, cwd=tmp_path).returncode == 0
    before = {p: p.read_bytes() for p in out.iterdir()}
    proc = subprocess.Popen(
        mascot_argv("run", SCENARIO, "--out", out, "--no-plots", *LONG),
        cwd=tmp_path,
        env=cli_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(4.0)  # imports done, the mission (about a minute of work) under way
    assert proc.poll() is None, "the run ended before the signal"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert err.strip().splitlines()[-1] == "interrupted" and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no .run.* staging folder
    assert {p: p.read_bytes() for p in out.iterdir()} == before
