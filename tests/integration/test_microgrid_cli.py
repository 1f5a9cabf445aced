"""Microgrid scenarios through the CLI: bad input is one line with exit code 2; runs write
their folder."""

import json

import pytest
from PIL import Image

from mascot.scenarios.registry import EXPERIMENTS_DIR

DAY = EXPERIMENTS_DIR / "ch8_example1_day.toml"
EX3 = EXPERIMENTS_DIR / "ch8_example3_converter.toml"

BAD = [
    pytest.param(DAY, ["consensus.gain=0.3"], ["consensus.gain", "1/D_max", "0.25"], id="gain"),
    pytest.param(
        DAY,
        ['consensus.graph="custom"', "consensus.edges=[[0,1],[2,3],[3,4]]"],
        ["consensus.graph", "connected"],
        id="disconnected",
    ),
    pytest.param(
        DAY, ["grid.batteries.capacity_ah=[50,0,150,200,250]"], ["capacity_ah"], id="capacity-0"
    ),
    pytest.param(DAY, ["grid.batteries.soc0=[0.9,1.2,0.7,0.8,0.6]"], ["soc0"], id="soc0-above-1"),
    pytest.param(DAY, ["grid.batteries.soc0=[0.9,0.5]"], ["soc0", "capacity_ah"], id="lengths"),
    pytest.param(
        DAY, ["grid.sources.max_current_a=[10,10]"], ["max_current_a", "names"], id="src-lengths"
    ),
    pytest.param(
        DAY,
        ['consensus.graph="ring"', "grid.batteries.capacity_ah=[1,2]", "grid.batteries.soc0=[0,1]"],
        ["consensus.graph", "ring"],
        id="ring-of-2",
    ),
    pytest.param(
        EX3, ['converter.filter="thesis_slow"'], ["converter.pi", "unstable", "margin"], id="pi"
    ),
    pytest.param(EX3, ["simulation.duration_s=10"], ["simulation.duration_s"], id="too-long"),
    pytest.param(DAY, ['profiles.source="file"'], ["profiles.file"], id="no-file"),
]


@pytest.mark.parametrize(("scenario", "sets", "words"), BAD)
def test_bad_microgrid_input(run_bad_input, tmp_path, scenario, sets, words):
    run_bad_input(scenario, sets, words, tmp_path)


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
    assert (out / "trace.npz").is_file() and (out / "scenario.resolved.toml").is_file()
    for name in ("soc", "battery_currents", "battery_currents_zoom", "bus_voltage", "current_loop"):
        with Image.open(out / f"{name}.png") as im:
            assert im.size[0] > 300 and im.size[1] > 300
    assert mascot("validate", out / "scenario.resolved.toml", cwd=tmp_path).returncode == 0
