"""Extreme values of the ch. 8 microgrid and ch. 7 grid keys: refused before any work.

Each case must exit 2 from both `mascot validate` and `mascot run` with exactly one stderr line
that starts with "error:" and names the key (and its range, where it has one), with no
traceback, no warning and nothing written: the ranges (`mascot.scenarios.schema.Range`) and
the cross-field checks keep 1e308, 1e-308 and 30-digit integers away from numpy.
"""

from __future__ import annotations

import pytest

CH7, CH8 = "ch7_grid_n9", "ch8_example1_day"
EX3, FULLDAY = "ch8_example3_converter", "ch8_fullday_converter"
BIG = str(10**30)
RANDOM = "grid.start=random"
HUGE_LOAD_CSV = "time_s,demand_a,pv1,pv2,wind\n0,1e300,1,1,0\n100000,1e300,1,1,0\n"

# name: (scenario, --set items, words the error line must hold)
CASES = {
    # ---- ch. 8: the cases
    "mg-dt-tiny": (CH8, ["simulation.dt_s=1e-308"], ["simulation.dt_s", "[1e-06, 3600] s"]),
    "mg-capacity-huge": (
        CH8,
        ["grid.batteries.capacity_ah=[1e308,1e308,1e308,1e308,1e308]"],
        ["grid.batteries.capacity_ah.0", "[0.001, 1e+06] Ah"],
    ),
    "mg-v-nom-huge": (CH8, ["grid.v_nom_v=1e308"], ["grid.v_nom_v", "[1, 1500] V"]),
    # ---- ch. 8: the rest of the sweep
    "mg-capacity-one-huge": (
        CH8,
        ["grid.batteries.capacity_ah=[50,100,1e308,200,250]"],
        ["grid.batteries.capacity_ah.2", "1e+06"],
    ),
    "mg-too-many-batteries": (
        CH8,
        [f"grid.batteries.capacity_ah=[{','.join(['1'] * 101)}]"],
        ["grid.batteries.capacity_ah", "100"],
    ),
    "mg-record-every-30-digits": (
        EX3,
        [f"simulation.record_every={BIG}"],
        ["simulation.record_every", "[1, 1e+09]"],
    ),
    "mg-c-bus-tiny": (CH8, ["grid.c_bus_f=1e-308"], ["grid.c_bus_f", "[1e-05, 100] F"]),
    "mg-ratings-huge": (
        CH8,
        ["grid.sources.max_current_a=[1e308,1e308,1e308]"],
        ["grid.sources.max_current_a.0", "[0.001, 10000] A"],
    ),
    "mg-demand-huge": (CH8, ["profiles.demand_peak_a=1e308"], ["profiles.demand_peak_a"]),
    "mg-sensor-range-huge": (
        CH8,
        ["sensors.enabled=true", "sensors.current_full_scale_a=1e308"],
        ["sensors.current_full_scale_a", "[0.001, 100000] A"],
    ),
    "mg-gain-tiny": (CH8, ["consensus.gain=1e-308"], ["consensus.gain", "[1e-06, 1]", "auto"]),
    "mg-edge-30-digits": (
        CH8,
        ['consensus.graph="custom"', f"consensus.edges=[[0,{BIG}]]"],
        ["consensus.edges", "[0, 99]"],
    ),
    "mg-tau-tiny": (
        CH8,
        ["voltage_regulation.enabled=true", "voltage_regulation.tau_s=1e-308"],
        ["voltage_regulation.tau_s", "[1e-06, 86400] s"],
    ),
    "mg-tau-unstable-ideal": (
        CH8,
        ["voltage_regulation.enabled=true", "voltage_regulation.tau_s=0.4"],
        ["voltage_regulation.tau_s", "simulation.dt_s", "0.4995"],
    ),
    "mg-tau-rings-converter": (
        EX3,
        ["voltage_regulation.enabled=true", "voltage_regulation.tau_s=0.001"],
        ["voltage_regulation.tau_s", "2 simulation.dt_s"],
    ),
    "mg-plant-gain-huge": (EX3, ["converter.gain_a=1e308"], ["converter.gain_a"]),
    "mg-ki-huge": (EX3, ["converter.ki=1e308"], ["converter.ki", "[0, 1e+06]"]),
    "mg-converter-samples": (
        FULLDAY,
        ["simulation.dt_s=1e-5", "simulation.record_every=100000"],
        ["simulation.duration_s", "current-loop samples", "1e+09"],
    ),
    "mg-file-load-huge": (
        CH8,
        ['profiles.source="file"', "profiles.file=HERE/huge.csv"],
        ["profiles.file", "demand_a", "100000 A"],
    ),
    # ---- ch. 7
    "grid-sample-huge": (CH7, ["metrics.sample_s=1e308"], ["metrics.sample_s", "(0, 1e+06] s"]),
    "grid-sample-beyond-run": (
        CH7,
        ["metrics.sample_s=601"],
        ["metrics.sample_s", "simulation.max_time_s"],
    ),
    "grid-kp-tiny": (CH7, ["grid.kp=1e-308"], ["grid.kp", "[0.01, 100]"]),
    "grid-kd-huge": (CH7, ["grid.kd=1e308"], ["grid.kd", "[0.01, 100]"]),
    "grid-m-tiny": (CH7, ["grid.m_mps=1e-308"], ["grid.m_mps", "[0.01, 20] m/s"]),
    "grid-cell-30-digits": (CH7, [f"grid.cells=[[0,0],[0,{BIG}]]"], ["grid.cells", "[-99, 99]"]),
    "grid-box-huge": (CH7, [RANDOM, "grid.start_box_m=1e308"], ["grid.start_box_m"]),
    "grid-rendezvous-crawl": (
        CH7,
        [RANDOM, "grid.rendezvous_speed_mps=1e-308"],
        ["grid.rendezvous_speed_mps", "[0.01, 20] m/s"],
    ),
    "grid-rendezvous-too-long": (
        CH7,
        [RANDOM, "grid.start_box_m=10000", "grid.rendezvous_speed_mps=0.1"],
        ["grid.rendezvous_speed_mps", "steps", "grid.start_box_m"],
    ),
    "grid-tolerance-tiny": (
        CH7,
        [RANDOM, "grid.rendezvous_tolerance_m=1e-308"],
        ["grid.rendezvous_tolerance_m", "[0.001, 100] m"],
    ),
}


@pytest.mark.parametrize("command", ["validate", "run"])
@pytest.mark.parametrize("name", list(CASES))
def test_extreme_value_is_one_line_naming_the_key(refuses, tmp_path, name, command):
    scenario, sets, words = CASES[name]
    (tmp_path / "huge.csv").write_text(HUGE_LOAD_CSV)
    refuses(command, scenario, [s.replace("HERE", str(tmp_path)) for s in sets], words, tmp_path)


# The ends of the ranges are values a scenario may use: they validate.
ACCEPTED = {
    "mg-range-ends": (
        CH8,
        [
            "simulation.duration_s=3600",
            "grid.v_nom_v=1500",
            "grid.c_bus_f=100",
            "grid.batteries.capacity_ah=[0.001,1e6,1,1,1]",
            "grid.sources.max_current_a=[1e4,0.001,1]",
            "sensors.enabled=true",
            "sensors.voltage_full_scale_v=3000",
            "sensors.bits=24",
            "consensus.gain=1e-6",
        ],
    ),
    "grid-range-ends": (
        CH7,
        [RANDOM, "grid.kp=100", "grid.kd=0.01", "grid.rendezvous_tolerance_m=100"],
    ),
}


@pytest.mark.parametrize("name", list(ACCEPTED))
def test_range_ends_validate(mascot_here, tmp_path, name):
    scenario, sets = ACCEPTED[name]
    proc = mascot_here("validate", scenario, *(a for s in sets for a in ("--set", s)), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "valid" in proc.stdout
