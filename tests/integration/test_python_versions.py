"""mascot runs on Python 3.11 to 3.13 (`requires-python`): every pinned dependency has a wheel
for each of them, so `pip install` needs no compiler there either. CI tests on 3.11; this asks
PyPI's index (a dry run, nothing installed) for the other two."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _pins() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        line = line.strip()
        if line and not line.startswith("#") and "==" in line:
            name, version = line.split("==")
            pins[name.lower().replace("_", "-")] = version
    return pins


def test_requires_python_allows_3_11_to_3_13():
    with (ROOT / "pyproject.toml").open("rb") as fh:
        spec = tomllib.load(fh)["project"]["requires-python"]
    assert spec == ">=3.11,<3.14"


@pytest.mark.slow
@pytest.mark.parametrize("version", ["3.12", "3.13"])
def test_every_pinned_dependency_has_a_wheel_for(version, tmp_path):
    pins = _pins()
    requirements = tmp_path / "requirements.txt"
    requirements.write_text("".join(f"{n}=={v}\n" for n, v in pins.items()))
    report = tmp_path / "report.json"
    done = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--dry-run", "--quiet", "--only-binary=:all:",
         "--python-version", version, "--ignore-installed", "--report", str(report),
         "-r", str(requirements)],
        capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    if done.returncode != 0 and "Could not fetch URL" in done.stderr + done.stdout:
        pytest.skip("the package index cannot be reached from here")
    assert done.returncode == 0, done.stderr[-2000:]
    resolved = {
        item["metadata"]["name"].lower().replace("_", "-"): item["metadata"]["version"]
        for item in json.loads(report.read_text())["install"]
    }
    assert resolved == pins
