"""Shared fixtures for the CLI integration tests: run the installed `mascot` console script
(`mascot`), or the same command line in this process (`mascot_here`, for the large tables of
bad input: a process start costs about 1.5 s, a refusal a few ms)."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import traceback
import warnings
from collections.abc import Callable
from pathlib import Path

import pytest

RunMascot = Callable[..., subprocess.CompletedProcess[str]]


def _cli_env() -> dict[str, str]:
    """The environment users get, minus anything that would colour or wrap rich's output."""
    env = dict(os.environ)
    for key in ("FORCE_COLOR", "TTY_COMPATIBLE", "TTY_INTERACTIVE"):
        env.pop(key, None)
    env.update({"NO_COLOR": "1", "COLUMNS": "200", "MPLBACKEND": "Agg"})
    return env


@pytest.fixture(scope="session")
def mascot_bin() -> Path:
    """The `mascot` console script of the venv running the tests."""
    path = Path(sys.executable).parent / "mascot"
    if not path.exists():
        pytest.skip(f"console script {path} is not installed")
    return path


@pytest.fixture(scope="session")
def mascot_argv(mascot_bin: Path) -> Callable[..., list[str]]:
    """argv for `mascot *args` (for tests that start several processes at once)."""

    def argv(*args: str | Path) -> list[str]:
        return [str(mascot_bin), *(str(a) for a in args)]

    return argv


@pytest.fixture(scope="session")
def cli_env() -> dict[str, str]:
    return _cli_env()


@pytest.fixture(scope="session")
def mascot(mascot_argv: Callable[..., list[str]], cli_env: dict[str, str]) -> RunMascot:
    """Run `mascot *args` as a subprocess in `cwd` and return the completed process."""

    def run(*args: str | Path, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            mascot_argv(*args),
            cwd=cwd,
            env=cli_env,
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )

    return run


@pytest.fixture(scope="session")
def mascot_here() -> RunMascot:
    """Run `mascot *args` in this process, as the console script would (`cli.dispatch`), in
    `cwd`; its stdout, stderr and exit code as a completed process. Whatever would reach the
    terminal of a real process is in its stderr: a traceback for an exception the command let
    through, and every warning it did not handle (Python prints those)."""
    from mascot.apps.cli import dispatch

    def run(*args: str | Path, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess[str]:
        argv = [str(a) for a in args]
        stdout, stderr = io.StringIO(), io.StringIO()
        with (
            contextlib.chdir(cwd),
            contextlib.redirect_stdout(stdout),
            contextlib.redirect_stderr(stderr),
            warnings.catch_warnings(record=True) as caught,
        ):
            warnings.simplefilter("always")
            try:
                code = dispatch(argv)
            except SystemExit as err:
                code = err.code if isinstance(err.code, int) else 1
            except Exception:  # noqa: BLE001 - what a real process would print
                traceback.print_exc(file=stderr)
                code = 1
        for w in caught:
            stderr.write(warnings.formatwarning(w.message, w.category, w.filename, w.lineno))
        return subprocess.CompletedProcess(argv, code, stdout.getvalue(), stderr.getvalue())

    return run


@pytest.fixture(scope="session")
def run_study() -> Callable[..., tuple[dict, dict[str, dict]]]:
    """`run_study(name, out, quick=...)` runs `mascot reproduce <name>` into `out` and returns
    its summary and every run's metrics (by run label)."""
    import json

    from mascot.run.registry import load_study
    from mascot.run.reproduce import reproduce_study

    def run(name: str, out: Path, *, quick: bool) -> tuple[dict, dict[str, dict]]:
        reproduce_study(name, load_study(name).runs(quick=quick), out, jobs=2)
        runs = {p.parent.name: json.loads(p.read_text()) for p in out.glob("runs/*/metrics.json")}
        return json.loads((out / "summary.json").read_text()), runs

    return run


def _tree(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")}


def _assert_refused(proc: subprocess.CompletedProcess[str], words: tuple[str, ...]) -> None:
    """What every refused input must get: exit 2, exactly one stderr line starting with
    "error:" that names each of `words`, no traceback or warning, nothing on stdout."""
    both = proc.stderr + proc.stdout
    assert "Traceback" not in both, proc.stderr
    assert "Warning" not in both, proc.stderr
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert proc.stdout.strip() == ""
    line = proc.stderr.strip()
    assert "\n" not in line and line.startswith("error:"), line
    for word in words:
        assert word in line, f"{word!r} not named in: {line}"


@pytest.fixture(scope="session")
def refuses(mascot_here: RunMascot) -> Callable[..., None]:
    """`refuses(command, scenario, sets, words, cwd)`: `mascot validate` or `mascot run`
    (into ./out, quiet) of `scenario` with each of `sets` as a --set refuses it as bad input
    must be refused (`_assert_refused`) and writes nothing in `cwd`."""

    def check(command: str, scenario: str, sets, words: tuple[str, ...], cwd: Path) -> None:
        args = [a for item in sets for a in ("--set", item)]
        if command == "run":
            args = ["--out", "out", "--quiet", *args]
        before = _tree(cwd)
        _assert_refused(mascot_here(command, scenario, *args, cwd=cwd), words)
        assert _tree(cwd) == before, f"written: {_tree(cwd) - before}"

    return check
