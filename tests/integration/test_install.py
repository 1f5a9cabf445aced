"""mascot from a normal (non-editable) install, as a user gets it from a wheel.

The editable install of the development venv finds everything in the source tree, so it cannot
show that the scenario files, the ch. 8 profile CSV and the benchmarks really ship inside the
package. This test builds a wheel from a copy of the working tree, installs it with `--no-deps`
into a fresh venv and runs the console script from a folder outside the repository.

The fresh venv gets the dependencies (numpy, casadi, ...) from the running venv through a
`.pth` file that lists the running venv's site-packages: a directory named in a `.pth` file is
put on sys.path, but the `.pth` files inside it are not executed, so the editable install's
`__editable__.mascot-*.pth` (which would put the repository's src/ on sys.path) stays inert.
The test asserts that `import mascot` resolves to the wheel's copy.

Needs setuptools>=68 and wheel in the running venv (the `test` extra); it skips only when a
build is impossible for an environmental reason (no venv module, build tools not installed).
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SHIPPED_SCENARIOS = sorted(p.stem for p in (REPO / "src" / "mascot" / "experiments").glob("*.toml"))
BENCH_MODULES = [
    f"mascot.benchmarks.bench_{b}"
    for b in ("ch4", "ch5", "ch6", "ch7", "ch8", "coverage_grid", "launch", "plant", "runtime")
]
# Not part of the project: left out of the copy the wheel is built from.
NOT_SOURCE = (
    ".git",
    ".venv",
    ".*_cache",
    ".hypothesis",
    "__pycache__",
    "*.egg-info",
    "build",
    "out",
)

# What the fresh interpreter reports about the mascot it imports (run with cwd outside REPO).
PROBE = """
import importlib, importlib.metadata, json, sys
import mascot
from mascot.benchmarks import benchmark_modules
from mascot.scenarios.files import EXPERIMENTS_DIR

dist = importlib.metadata.distribution("mascot")
modules = benchmark_modules()
print(json.dumps({
    "mascot": mascot.__file__,
    "dist": str(dist.locate_file("")),
    "direct_url": dist.read_text("direct_url.json"),
    "experiments_dir": str(EXPERIMENTS_DIR),
    "bench_modules": modules,
    "bench_files": [importlib.import_module(m).__file__ for m in modules],
    "sys_path": sys.path,
}))
"""


def _build_tools_missing() -> str | None:
    """Why a wheel cannot be built in this environment, or None."""
    if importlib.util.find_spec("venv") is None:
        return "the `venv` module is not available"
    if importlib.util.find_spec("pip") is None:
        return "pip is not installed in the running venv"
    try:
        setuptools_version = importlib.metadata.version("setuptools")
        importlib.metadata.version("wheel")
    except importlib.metadata.PackageNotFoundError as err:
        return f"{err.name} is not installed: pip install -c constraints.txt -e '.[test]'"
    if int(setuptools_version.split(".")[0]) < 68:
        return f"setuptools {setuptools_version} < 68: pip install -c constraints.txt -e '.[test]'"
    return None


def _env() -> dict[str, str]:
    """The user's environment minus anything that could put the source tree on sys.path."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env.pop("VIRTUAL_ENV", None)
    env.update({"PYTHONNOUSERSITE": "1", "NO_COLOR": "1", "COLUMNS": "200", "MPLBACKEND": "Agg"})
    return env


def _run(argv: list[str | Path], *, cwd: Path, timeout: float = 60) -> str:
    """Run argv, fail the test with its output unless it exits 0; return stdout."""
    proc = subprocess.run(
        [str(a) for a in argv],
        cwd=cwd,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    assert proc.returncode == 0, (
        f"{' '.join(map(str, argv))} exited {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    )
    return proc.stdout


def _is_within(path: str | Path, folder: Path) -> bool:
    return Path(path).resolve().is_relative_to(folder.resolve())


def test_wheel_install_runs_outside_the_repository(tmp_path):
    reason = _build_tools_missing()
    if reason is not None:
        pytest.skip(f"cannot build a wheel here: {reason}")
    work = tmp_path / "work"  # the user's folder, outside the repository
    work.mkdir()

    # Build from a copy so that setuptools' build/ and *.egg-info stay out of the work tree.
    source = tmp_path / "source"
    shutil.copytree(REPO, source, symlinks=True, ignore=shutil.ignore_patterns(*NOT_SOURCE))
    dist = tmp_path / "dist"
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "--no-input"]
    _run([*pip, "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", dist, source], cwd=work)
    (wheel,) = dist.glob("mascot-*.whl")

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=work)
    python = venv / "bin" / "python"
    # Install before the .pth below exists: pip must not see the editable mascot of the running
    # venv (it would offer to uninstall it).
    _run([*pip, "--python", python, "install", "-q", "--no-deps", "--no-index", wheel], cwd=work)
    site_packages = Path(
        _run(
            [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=work
        ).strip()
    )
    running = dict.fromkeys(sysconfig.get_paths()[k] for k in ("purelib", "platlib"))
    (site_packages / "_mascot_test_deps.pth").write_text("".join(f"{p}\n" for p in running))

    info = json.loads(_run([python, "-c", PROBE], cwd=work))
    package = site_packages / "mascot"
    assert Path(info["mascot"]) == package / "__init__.py", info["mascot"]
    # The running venv's site-packages is on sys.path (it may live inside REPO), the source
    # tree is not: neither src/ (the editable .pth) nor the repository root.
    on_path = [Path(p).resolve() for p in info["sys_path"] if p]
    assert not [p for p in on_path if p == REPO or _is_within(p, REPO / "src")], on_path
    assert Path(info["dist"]) == site_packages, "importlib.metadata finds another mascot"
    assert '"editable": true' not in (info["direct_url"] or ""), info["direct_url"]

    # Package data: every shipped scenario and the ch. 8 Example 3 profile.
    experiments = package / "experiments"
    assert Path(info["experiments_dir"]) == experiments
    assert sorted(p.stem for p in experiments.glob("*.toml")) == SHIPPED_SCENARIOS
    assert (experiments / "profiles" / "ch8_example3.csv").is_file()
    assert info["bench_modules"] == BENCH_MODULES
    assert all(Path(f).parent == package / "benchmarks" for f in info["bench_files"])

    mascot = venv / "bin" / "mascot"
    listed = _run([mascot, "list"], cwd=work)
    names = set(re.findall(r"\b(ch\d+_\w+)\b", listed))  # the name and file columns
    assert names == set(SHIPPED_SCENARIOS), listed
    assert {"ch4_sine_n5", "ch7_grid_n9", "ch8_example1_day"} <= names

    # A shipped scenario by name, read from the installed package data.
    run = work / "run"
    short = ["--set", "simulation.max_time_s=2", "--set", "swarm.n_agents=2"]
    _run([mascot, "run", "ch4_sine_n5", "--out", run, "--no-plots", "--quiet", *short], cwd=work)
    metrics = json.loads((run / "metrics.json").read_text(encoding="utf-8"))
    ran = {k: metrics.get(k) for k in ("scenario", "n_agents", "mission_time_s")}
    assert ran == {"scenario": "ch4_sine_n5", "n_agents": 2, "mission_time_s": 2.0}, ran
