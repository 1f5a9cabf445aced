"""Microgrid scenarios through the CLI: bad input is one line with exit code 2; runs write
their folder."""

import json

import pytest
from PIL import Image

from mascot.scenarios.files import EXPERIMENTS_DIR

DAY = EXPERIMENTS_DIR / "ch8_example1_day.toml"
EX2 = EXPERIMENTS_DIR / "ch8_example2_mode4.toml"
EX3 = EXPERIMENTS_DIR / "ch8_example3_converter.toml"
TEN = [  # ten batteries on a complete graph: D_max = 9
    "grid.batteries.capacity_ah=[10,20,30,40,50,60,70,80,90,100]",
    "grid.batteries.soc0=[" + ",".join(["0.5"] * 10) + "]",
]


@pytest.mark.parametrize(
    ("content", "words"),
    [
        ("time_s,demand_a,pv1,pv2,wind\n0,5,1,1,0\n10,nan,1,1,0\n", ["demand_a", "NaN"]),
        ("time_s,demand_a,pv1,pv2,wind\n0,5,1,1,0\n10,5,-1,1,0\n", ["pv1"]),
        ("time_s,demand_a,pv1,pv2\n0,5,1,1\n10,5,1,1\n", ["wind"]),
    ],
    ids=["nan", "negative", "missing-column"],
)
def test_bad_profile_files(mascot, tmp_path, content, words):
    words = ["profiles.file", *words]  # the key first, then the file's problem
    (tmp_path / "day.csv").write_text(content)
    proc = mascot(
        "validate", DAY, "--set", 'profiles.source="file"',
        "--set", f'profiles.file="{tmp_path / "day.csv"}"', cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    line = proc.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    for word in words:
        assert word in line, (word, line)


def test_ten_batteries_validate_with_the_default_gain(mascot, tmp_path):
    """consensus.gain = "auto" (the default): 0.2 is not admissible for a complete graph of
    10 (1/D_max = 1/9), so the largest admissible gain is used."""
    args = ["validate", EX2]
    for item in TEN:
        args += ["--set", item]
    proc = mascot(*args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr


def test_example3_run_writes_metrics_trace_and_plots(mascot, tmp_path):
    out = tmp_path / "ex3"
    proc = mascot("run", EX3, "--out", out, "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    for key in (
        "soc_spread_final", "consensus_time_s", "circulating_current_events",
        "unserved_energy_wh", "curtailed_energy_wh", "bus_voltage_max_dev_v",
        "time_in_mode_s", "charge_balance_error_ah",
    ):  # fmt: skip
        assert key in metrics
    assert set(metrics["load_estimate_error_a"]) == {"p50", "p95", "max"}
    assert metrics["load_estimate_error_a"]["max"] >= 10.0  # exact readings, one sample late
    assert (out / "trace.npz").is_file() and (out / "scenario.resolved.toml").is_file()
    for name in ("soc", "battery_currents", "battery_currents_zoom", "bus_voltage", "current_loop"):
        with Image.open(out / f"{name}.png") as im:
            assert im.size[0] > 300 and im.size[1] > 300
    assert mascot("validate", out / "scenario.resolved.toml", cwd=tmp_path).returncode == 0
