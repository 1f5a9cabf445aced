"""Microgrid scenarios through the CLI: bad input is one line with exit code 2; runs write
their folder."""

import json

import pytest
from PIL import Image

from mascot.scenarios.registry import EXPERIMENTS_DIR

DAY = EXPERIMENTS_DIR / "ch8_example1_day.toml"
EX2 = EXPERIMENTS_DIR / "ch8_example2_mode4.toml"
EX3 = EXPERIMENTS_DIR / "ch8_example3_converter.toml"
TEN = [  # ten batteries on a complete graph: D_max = 9
    "grid.batteries.capacity_ah=[10,20,30,40,50,60,70,80,90,100]",
    "grid.batteries.soc0=[" + ",".join(["0.5"] * 10) + "]",
]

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
    pytest.param(EX3, ['converter.filter="slow"'], ["converter.ki", "unstable", "margin"], id="pi"),
    pytest.param(
        EX3, ['converter.filter="thesis_slow"'], ["converter.filter", "'slow'"], id="old-name"
    ),
    pytest.param(
        EX3, ["simulation.duration_s=10"], ["simulation.duration_s", "3.5 s"], id="too-long"
    ),
    pytest.param(DAY, ['profiles.source="file"'], ["profiles.file"], id="no-file"),
    pytest.param(
        DAY,
        ['profiles.source="file"', 'profiles.file="nope.csv"'],
        ["profiles.file", "not found"],
        id="missing-file",
    ),
    pytest.param(
        DAY,
        ["simulation.dt_s=600", "simulation.duration_s=300"],
        ["simulation.dt_s", "simulation.duration_s", "at least one"],
        id="dt-above-duration",
    ),
    pytest.param(
        DAY, ["simulation.duration_s=1e12"], ["simulation.duration_s", "31536000"], id="absurd"
    ),
    pytest.param(
        DAY,  # a year at 1 s: 31.5 M steps, 8 GiB of trace
        ["simulation.duration_s=31536000"],
        ["simulation.duration_s", "GiB", "simulation.dt_s"],
        id="trace-too-big",
    ),
    pytest.param(
        EX3,  # a day at 1 ms, every sample kept: 22 GiB
        ["simulation.duration_s=86400"],
        ["simulation.duration_s", "GiB", "simulation.record_every"],
        id="converter-trace-too-big",
    ),
    pytest.param(
        DAY,
        ["grid.signalling_window_s=1.0"],
        ["grid.signalling_window_s", "simulation.dt_s"],
        id="window-fills-the-step",
    ),
    pytest.param(
        DAY,
        ["sensors.enabled=true", "sensors.voltage_full_scale_v=40"],
        ["sensors.voltage_full_scale_v", "grid.v_nom_v"],
        id="sensor-range",
    ),
    pytest.param(
        DAY, ["sensors.current_noise_a=true"], ["sensors.current_noise_a", "true/false"], id="bool"
    ),
    pytest.param(DAY, ["sensors.bits=40"], ["sensors.bits", "24"], id="bits"),
    pytest.param(EX2, [*TEN, "consensus.gain=0.2"], ["consensus.gain", "0.1111"], id="gain-10"),
    pytest.param(
        DAY,
        ['consensus.gain="big"'],
        ['consensus.gain: must be a number > 0 or "auto"'],
        id="gain-word",
    ),
    pytest.param(
        DAY,
        ["voltage_regulation.enabled=1"],
        ['voltage_regulation.enabled: must be true, false or "auto", got 1'],
        id="enabled-number",
    ),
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
