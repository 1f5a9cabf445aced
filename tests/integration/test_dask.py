"""`mascot sweep --engine dask`: the same plan on a Dask cluster (a scheduler and two worker
processes on 127.0.0.1) gives the numbers of the local engine, run for run.

The base scenario reads a CSV profile (Example 3's), which the workers get from the run
spec, not from the file. Skipped when the optional extra mascot[dask] is not installed.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

SWEEP = """kind = "sweep"
name = "ex3"
base = "ch8_example3_converter"
seeds = 2

[set]
output.plots = false

[vary]
sensors.enabled = [false, true]
"""


@pytest.fixture(scope="module")
def scheduler():
    """The address of a local scheduler with two single-threaded worker processes."""
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        yield cluster.scheduler_address


def _runs(folder: Path) -> dict[str, dict]:
    return {p.parent.name: json.loads(p.read_text()) for p in folder.glob("runs/*/metrics.json")}


def test_a_dask_cluster_gives_the_numbers_of_the_local_engine(mascot, tmp_path, scheduler):
    path = tmp_path / "ex3.toml"
    path.write_text(SWEEP)
    local = mascot("sweep", path, "--out", "local", "--quiet", "--jobs", "2", cwd=tmp_path)
    assert local.returncode == 0, local.stderr
    remote = mascot("sweep", path, "--out", "dask", "--quiet", "--engine", "dask",
                    "--address", scheduler, cwd=tmp_path)  # fmt: skip
    assert remote.returncode == 0, remote.stderr
    assert remote.stdout.strip() == "results in dask"
    runs = _runs(tmp_path / "dask")
    assert sorted(runs) == ["p0_run0", "p0_run1", "p1_run0", "p1_run1"]
    assert runs == _runs(tmp_path / "local")  # every metric, every run (and the hashes)
    # The sensors' seeds matter: the two runs of the sensor point differ.
    assert runs["p1_run0"]["load_estimate_error_a"] != runs["p1_run1"]["load_estimate_error_a"]
    summary = json.loads((tmp_path / "dask" / "summary.json").read_text())
    assert summary == json.loads((tmp_path / "local" / "summary.json").read_text())
