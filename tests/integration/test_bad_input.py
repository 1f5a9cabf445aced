"""Bad input, every command and every scenario kind: one table of cases.

Each case must exit 2 with exactly one line on stderr that starts with "error:" and names the
key or argument (the case's words), print no traceback and nothing on stdout, and write
nothing: the working folder holds exactly what the case put there before. Scenario cases run
through `mascot validate` as well as `mascot run` (or `compare`): both must refuse them.
The cases run the command line in this process (`mascot_here`), but those that could block
on a FIFO; `test_the_console_script_refuses_alike` runs a sample through the installed
script, so what is checked here is what a user's shell sees.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest

from mascot.scenarios.files import EXPERIMENTS_DIR

BROKEN_TOML = 'name = "unterminated\n[simulation\nts_s = 0.1\n'
DUPLICATE_LABELS = """kind = "comparison"
[[runs]]
label = "grid"
scenario = "{ch7}"
[[runs]]
label = "grid"
scenario = "{ch7}"
set = ["grid.gamma_m=1.5"]
"""
SLUG_CLASH = DUPLICATE_LABELS.replace('label = "grid"\nscenario', 'label = "Grid!"\nscenario', 1)
ONE_RUN = 'kind = "comparison"\n[[runs]]\nlabel = "a"\nscenario = "{ch7}"\n'
NOT_THE_SAME = DUPLICATE_LABELS.replace('label = "grid"\nscenario', 'label = "b"\nscenario', 1)
NOT_THE_SAME = NOT_THE_SAME.replace('set = ["grid.gamma_m=1.5"]', 'set = ["path.amplitude_m=10"]')
# The default sine path runs from x = 20 to 140 m: it leaves this square.
SQUARE_AREA = 'kind = "swarm"\n[area]\nvertices = [[0, 0], [100, 0], [100, 100], [0, 100]]\n'
MISSING_RUN = (
    'kind = "comparison"\n'
    + '[[runs]]\nlabel = "{}"\nscenario = "nope.toml"\n'.format("a")
    + ONE_RUN.split("\n", 1)[1].replace('"a"', '"b"')
)


def sweep_file(
    head: str = "", vary: str = "sensors.bits = [10, 12]", tables: str = "", *, top: str = ""
) -> str:
    """A sweep of Example 1; `top` replaces its base and seeds, `head` adds keys before its
    tables."""
    top = top or 'base = "ch8_example1_day"\nseeds = 2'
    return f'kind = "sweep"\nname = "s"\n{top}\n{head}\n{tables}\n[vary]\n{vary}\n'


SWEEP_CMDS = ("sweep", "validate")
# Both commands plan a sweep with the same call (apps.sweep.load_sweep): the cases of a point's
# scenario run through both, the rest through validate only (each call costs seconds).
SWEEP_FILE = ("validate",)
UNREACHABLE = "--engine dask --address tcp://127.0.0.1:1"


@dataclass(frozen=True)
class Case:
    commands: tuple[str, ...]  # "run", "validate", "compare", or a raw command line
    target: object = None  # shipped name, "missing", "dir", or (file name, content)
    sets: tuple[str, ...] = ()
    args: tuple[str, ...] = ()  # extra arguments (run/compare/raw commands only)
    words: tuple[str, ...] = ()  # what the error line must name


SCEN = ("run", "validate")
FROM_FILE = ('profiles.source="file"',)
CH4, CH7, CH8 = "ch4_sine_n5", "ch7_grid_n9", "ch8_example1_day"
CH6 = "ch6_expA_n5"
CH5 = "ch5_rect_n3"
CMP = "ch7_vs_ch4_n9"

CASES = {
    # ---- files and names
    "missing-file": Case(SCEN, "missing", words=("missing.toml", "not found")),
    "unknown-name": Case(SCEN, "ch4_nope", words=("ch4_nope", "mascot list")),
    "directory": Case(SCEN, "dir", words=("is a directory",)),
    "binary-file": Case(SCEN, ("blob.toml", b"\xff\xfe\x00\x81binary"), words=("not UTF-8",)),
    "fifo": Case(SCEN, "fifo", words=("pipe.toml", "FIFO")),  # validate blocked for ever
    "symlink-loop": Case(SCEN, "loop", words=("loop.toml", "link loop")),
    "broken-link": Case(SCEN, "gone", words=("gone.toml", "does not exist")),
    "device": Case(SCEN, "/dev/zero", words=("/dev/zero", "device")),
    "too-large": Case(SCEN, "large", words=("huge.toml", "MiB")),
    "shipped-path-elsewhere": Case(
        SCEN, "experiments/ch4_sine_n5.toml", words=("not found", "`ch4_sine_n5`")
    ),  # fmt: skip
    "invalid-toml": Case(SCEN, ("broken.toml", BROKEN_TOML), words=("broken.toml", "invalid TOML")),
    "empty-file": Case(SCEN, ("empty.toml", ""), words=("kind", "missing")),
    "strategy-list": Case(SCEN, CH7, ('strategy=["grid"]',), words=("strategy", "grid")),
    "huge-sample-time": Case(
        SCEN, CH4, ("simulation.ts_s=1e308",), words=("simulation.ts_s", "(0, 10]")
    ),
    "huge-radius": Case(
        SCEN, "ch4_semicircle_n5", ("path.radius_m=1e308",), words=("path.radius_m",)
    ),
    "huge-delay": Case(
        SCEN, CH4, ("comm.delay_steps=1000000000",), words=("comm.delay_steps", "[0, 1000]")
    ),
    "huge-delay-ch6": Case(
        SCEN, CH6, ("comm.delay_steps=1000000000",), words=("comm.delay_steps",)
    ),
    "tiny-bandwidth-cell": Case(SCEN, CH4, ("bandwidth.cell_m=1e-9",), words=("bandwidth.cell_m",)),
    "bandwidth-nodes": Case(
        SCEN, CH4, ("bandwidth.cell_m=0.01",), words=("bandwidth.cell_m", "nodes")
    ),
    "huge-vertices": Case(
        SCEN,
        CH4,
        ("area.vertices=[[0,0],[1e308,0],[1e308,1e308],[0,1e308]]",),
        words=("area.vertices", "100 km"),
    ),
    "huge-int-agents": Case(SCEN, CH4, ("swarm.n_agents=" + "9" * 30,), words=("swarm.n_agents",)),
    "set-newline": Case(SCEN, CH4, ("swarm.n_agents=3\nnmpc.np=0",), words=("line break",)),
    "set-second-equals": Case(SCEN, CH4, ("swarm.n_agents=3=4",), words=("second '='",)),
    "set-bad-key": Case(SCEN, CH4, ("swarm n_agents=3",), words=("dotted key",)),
    "no-kind": Case(
        SCEN, ("nokind.toml", 'name = "x"\n[swarm]\nn_agents = 3\n'), words=("kind", "missing")
    ),  # fmt: skip
    "unknown-kind-file": Case(SCEN, ("k.toml", 'kind = "drone_show"\n'), words=("drone_show",)),
    "comparison-to-run": Case(("run",), CMP, words=("mascot compare",)),
    # ---- ch. 4 keys and types
    "unknown-key": Case(SCEN, CH4, ("nmpc.npp=3",), words=("nmpc.npp", "unknown key")),
    "unknown-nested-key": Case(
        SCEN,
        CH4,
        ("nmpc.weights.leader_tracking.w_q=1",),
        words=("nmpc.weights.leader_tracking.w_q",),
    ),  # fmt: skip
    "type-quoted": Case(SCEN, CH4, ('swarm.n_agents="six"',), words=("swarm.n_agents", "six")),
    "type-bare-word": Case(SCEN, CH4, ("swarm.n_agents=six",), words=("swarm.n_agents",)),
    "float-for-count": Case(SCEN, CH4, ("swarm.n_agents=5.0",), words=("swarm.n_agents",)),
    "bool-for-count": Case(SCEN, CH4, ("nmpc.nc=true",), words=("nmpc.nc", "not a number")),
    "bool-for-float": Case(SCEN, CH4, ("simulation.ts_s=false",), words=("simulation.ts_s",)),
    "int-for-bool": Case(SCEN, CH4, ("output.plots=1",), words=("output.plots",)),
    "number-for-string": Case(SCEN, CH4, ("name=3",), words=("name",)),
    "date-for-seed": Case(SCEN, CH4, ("seed=1979-05-27",), words=("seed",)),
    "infinite-time": Case(
        SCEN, CH4, ("simulation.max_time_s=inf",), words=("simulation.max_time_s", "finite")
    ),  # fmt: skip
    "nan-weight": Case(
        SCEN,
        CH4,
        ("nmpc.weights.leader_tracking.w_p=nan",),
        words=("nmpc.weights.leader_tracking.w_p", "finite"),
    ),  # fmt: skip
    "nan-in-waypoints": Case(
        SCEN,
        CH4,
        ('path.kind="road"', "path.waypoints_m=[[0,0],[nan,1]]"),
        words=("path.waypoints_m",),
    ),  # fmt: skip
    "np-zero": Case(SCEN, CH4, ("nmpc.np=0",), words=("nmpc.np",)),
    # another path kind on a file of the sine path: its keys named as the sine path's, once
    "road-on-the-sine-file": Case(
        SCEN,
        CH4,
        ('path.kind="road"',),
        words=("path.kind = 'road' has no x_start_m, x_end_m", "keys of path.kind = 'sine'"),
    ),  # fmt: skip
    "lawnmower-on-the-figure-eight-file": Case(
        SCEN,
        "ch6_expC_n5",
        ('path.kind="lawnmower"',),
        words=("path.kind = 'lawnmower' has no half_width_m", "path.kind = 'figure_eight'"),
    ),  # fmt: skip
    "nc-above-np": Case(SCEN, CH4, ("nmpc.nc=7",), words=("nmpc.nc", "np (5)", "got 7")),
    "z-min-above-max": Case(SCEN, CH4, ("altitude.z_min_m=12",), words=("altitude.z_min_m",)),
    "aperture-180": Case(SCEN, CH4, ("camera.aperture_deg=180",), words=("camera.aperture_deg",)),
    "one-nmpc-agent": Case(SCEN, CH4, ("swarm.n_agents=1",), words=("swarm.n_agents",)),
    "path-leaves-area": Case(
        SCEN, "ch4_sine_n3", ("area.width_m=50",), words=("path", "area.width_m")
    ),  # fmt: skip
    "path-leaves-polygon": Case(
        SCEN, ("square.toml", SQUARE_AREA), words=("path", "area.vertices")
    ),
    "area-bow-tie": Case(
        SCEN,
        CH4,
        ("area.vertices=[[0,0],[1,1],[1,0],[0,1]]",),
        words=("area.vertices", "self-intersecting"),
    ),  # fmt: skip
    "area-two-vertices": Case(
        SCEN, CH4, ("area.vertices=[[0,0],[1,1]]",), words=("area.vertices", "at least 3", "got 2")
    ),  # fmt: skip
    "area-on-a-line": Case(
        SCEN, CH7, ("area.vertices=[[0,0],[1,0],[2,0]]",), words=("area.vertices", "positive area")
    ),  # fmt: skip
    "area-nan-vertex": Case(
        SCEN, CH4, ("area.vertices=[[0,0],[nan,1],[1,1]]",), words=("area.vertices", "finite")
    ),  # fmt: skip
    "area-vertices-and-width": Case(
        SCEN, CH4, ("area.width_m=120",), words=("area.vertices", "not both", "area.width_m")
    ),  # fmt: skip
    "ts-zero": Case(SCEN, CH4, ("simulation.ts_s=0",), words=("simulation.ts_s",)),
    "unknown-path-kind": Case(SCEN, CH4, ('path.kind="zigzag"',), words=("path.kind", "zigzag")),
    "unknown-backend": Case(SCEN, CH4, ('nmpc.backend="acados2"',), words=("nmpc.backend",)),
    "unknown-strategy": Case(SCEN, CH4, ('strategy="voronoi"',), words=("strategy", "voronoi")),
    "negative-seed": Case(SCEN, CH4, ("seed=-1",), words=("seed",)),
    "unknown-bandwidth-kind": Case(
        SCEN,
        CH4,
        ("bandwidth.kind=foo",),
        words=("bandwidth.kind", "'uniform', 'diagonal', 'horizontal' or 'hotspots'", "foo"),
    ),
    "bandwidth-transition-negative": Case(
        SCEN, CH7, ("bandwidth.transition_m=-1",), words=("bandwidth.transition_m",)
    ),
    "bandwidth-hotspot-unknown-key": Case(
        SCEN,
        CH4,
        ("bandwidth.hotspots=[{x_m=1, y_m=2, peak=3, sigma_m=4}]",),
        words=("bandwidth.hotspots.0.peak_kbps", "bandwidth.hotspots.0.peak"),
    ),
    "two-errors-at-once": Case(
        SCEN, CH4, ("nmpc.np=0", "camera.aperture_deg=0"), words=("nmpc.np", "camera.aperture_deg")
    ),  # fmt: skip
    # ---- ch. 4 physics
    "leader-faster-than-followers": Case(
        SCEN, CH4, ("nmpc.leader_uxy_max_mps=1.2",), words=("nmpc.leader_uxy_max_mps", "follower")
    ),  # fmt: skip
    "path-faster-than-leader": Case(
        SCEN, CH4, ("path.speed_mps=0.9",), words=("path.speed_mps", "keep up")
    ),  # fmt: skip
    "step-beyond-safety": Case(
        SCEN, CH4, ("simulation.ts_s=2",), words=("simulation.ts_s", "safety distance")
    ),  # fmt: skip
    "start-inside-safety": Case(
        SCEN,
        CH4,
        ("swarm.initial_spacing_m=3",),
        words=("swarm.initial_spacing_m", "safety distance"),
    ),  # fmt: skip
    "crowded-start": Case(SCEN, CH4, ("swarm.n_agents=20",), words=("swarm.initial_spacing_m",)),
    "trace-too-long": Case(
        SCEN, CH4, ("simulation.max_time_s=1e9",), words=("simulation.max_time_s", "steps")
    ),  # fmt: skip
    # ---- --set syntax
    "set-without-equals": Case(SCEN, CH4, ("nmpc",), words=("--set", "KEY=VALUE")),
    "set-empty-key": Case(SCEN, CH4, ("=3",), words=("--set", "KEY=VALUE")),
    "set-empty-key-part": Case(SCEN, CH4, ("nmpc..np=3",), words=("--set", "nmpc..np")),
    "set-into-a-value": Case(SCEN, CH4, ("simulation.ts_s.x=1",), words=("simulation.ts_s",)),
    # ---- ch. 7 grid
    "grid-not-admissible": Case(
        SCEN,
        CH7,
        ("grid.cells=[[0,0],[1,1]]",),
        words=("grid.cells", "Definition 1", "(1, 1)", "missing (0, 1), (1, 0)", "rule 2"),
    ),  # fmt: skip
    "grid-duplicate-cell": Case(
        SCEN, CH7, ("grid.cells=[[0,0],[0,1],[0,1]]",), words=("grid.cells", "listed twice")
    ),  # fmt: skip
    "grid-too-many-cells": Case(
        SCEN,
        CH7,
        ("grid.cells=[" + ",".join(f"[0,{j}]" for j in range(101)) + "]",),
        words=("grid.cells", "100"),
    ),  # fmt: skip
    "grid-gamma-too-big": Case(SCEN, CH7, ("grid.gamma_m=13",), words=("grid.gamma_m",)),
    "grid-start-inside-safety": Case(
        SCEN, CH7, ("grid.gamma_m=9",), words=("grid.gamma_m", "safety distance")
    ),  # fmt: skip
    "grid-path-faster-than-m": Case(
        SCEN, CH7, ("path.speed_mps=1.2",), words=("path.speed_mps", "grid.m_mps")
    ),  # fmt: skip
    "grid-rendezvous-speed": Case(
        SCEN, CH7, ("grid.rendezvous_speed_mps=1.5",), words=("grid.rendezvous_speed_mps",)
    ),  # fmt: skip
    "grid-step-beyond-safety": Case(
        SCEN,
        CH7,
        ("simulation.ts_s=1.5", "metrics.sample_s=1.5"),
        words=("simulation.ts_s", "safety distance"),
    ),  # fmt: skip
    "grid-random-start-too-close": Case(
        SCEN,
        CH7,
        ('grid.start="random"', "grid.start_min_separation_m=4"),
        words=("grid.start_min_separation_m",),
    ),  # fmt: skip
    "grid-kp-infinite": Case(SCEN, CH7, ("grid.kp=inf",), words=("grid.kp", "finite")),
    "grid-altitude-outside": Case(
        SCEN, CH7, ("grid.initial_altitude_m=20",), words=("grid.initial_altitude_m",)
    ),  # fmt: skip
    "grid-trace-too-long": Case(
        SCEN, CH7, ("simulation.max_time_s=1e7",), words=("simulation.max_time_s",)
    ),  # fmt: skip
    # ---- ch. 8 microgrid
    "mg-dt-above-duration": Case(
        SCEN,
        CH8,
        ("simulation.dt_s=100", "simulation.duration_s=10"),
        words=("simulation.dt_s", "simulation.duration_s"),
    ),  # fmt: skip
    "mg-soc-above-one": Case(
        SCEN, CH8, ("grid.batteries.soc0=[1.2,0.5,0.7,0.8,0.6]",), words=("grid.batteries.soc0",)
    ),  # fmt: skip
    "mg-soc-length": Case(
        SCEN, CH8, ("grid.batteries.soc0=[0.5,0.5]",), words=("grid.batteries.soc0",)
    ),  # fmt: skip
    "mg-gain-too-big": Case(SCEN, CH8, ("consensus.gain=0.9",), words=("consensus.gain", "8.4")),
    "mg-ring-of-two": Case(
        SCEN,
        CH8,
        (
            'consensus.graph="ring"',
            "grid.batteries.capacity_ah=[1,2]",
            "grid.batteries.soc0=[0.5,0.6]",
        ),
        words=("consensus.graph",),
    ),  # fmt: skip
    "mg-custom-edge": Case(
        SCEN,
        CH8,
        ('consensus.graph="custom"', "consensus.edges=[[0,9]]"),
        words=("consensus.edges",),
    ),  # fmt: skip
    "mg-file-without-path": Case(SCEN, CH8, ('profiles.source="file"',), words=("profiles.file",)),
    "mg-file-missing": Case(
        SCEN, CH8, ('profiles.source="file"', 'profiles.file="nope.csv"'), words=("profiles.file",)
    ),  # fmt: skip
    "mg-unknown-plant": Case(SCEN, CH8, ('simulation.plant="dc"',), words=("simulation.plant",)),
    "mg-duration-infinite": Case(
        SCEN, CH8, ("simulation.duration_s=inf",), words=("simulation.duration_s",)
    ),  # fmt: skip
    "mg-unstable-pi": Case(
        SCEN, "ch8_example3_converter", ("converter.ki=4000",), words=("converter",)
    ),  # fmt: skip
    "mg-sources-not-built-in": Case(
        SCEN, CH8, ('grid.sources.names=["a","b","c"]',), words=("grid.sources.names",)
    ),  # fmt: skip
    "mg-animate": Case(("run",), CH8, args=("--animate",), words=("--animate",)),
    # ---- more ch. 7 and ch. 8 keys
    "mg-gain": Case(
        SCEN,
        "ch8_example1_day",
        ("consensus.gain=0.3",),
        words=("consensus.gain", "1/D_max", "0.25"),
    ),
    "mg-disconnected": Case(
        SCEN,
        "ch8_example1_day",
        ('consensus.graph="custom"', "consensus.edges=[[0,1],[2,3],[3,4]]"),
        words=("consensus.graph", "connected"),
    ),
    "mg-capacity-0": Case(
        SCEN,
        "ch8_example1_day",
        ("grid.batteries.capacity_ah=[50,0,150,200,250]",),
        words=("capacity_ah",),
    ),
    "mg-soc0-above-1": Case(
        SCEN, "ch8_example1_day", ("grid.batteries.soc0=[0.9,1.2,0.7,0.8,0.6]",), words=("soc0",)
    ),
    "mg-lengths": Case(
        SCEN, "ch8_example1_day", ("grid.batteries.soc0=[0.9,0.5]",), words=("soc0", "capacity_ah")
    ),
    "mg-src-lengths": Case(
        SCEN,
        "ch8_example1_day",
        ("grid.sources.max_current_a=[10,10]",),
        words=("max_current_a", "names"),
    ),
    "mg-ring-of-2": Case(
        SCEN,
        "ch8_example1_day",
        ('consensus.graph="ring"', "grid.batteries.capacity_ah=[1,2]", "grid.batteries.soc0=[0,1]"),
        words=("consensus.graph", "ring"),
    ),
    "mg-pi": Case(
        SCEN,
        "ch8_example3_converter",
        ('converter.filter="slow"',),
        words=("converter.ki", "unstable", "margin"),
    ),
    "mg-old-name": Case(
        SCEN,
        "ch8_example3_converter",
        ('converter.filter="thesis_slow"',),
        words=("converter.filter", "'slow'"),
    ),
    "mg-too-long": Case(
        SCEN,
        "ch8_example3_converter",
        ("simulation.duration_s=10",),
        words=("simulation.duration_s", "3.5 s"),
    ),
    "mg-no-file": Case(
        SCEN, "ch8_example1_day", ('profiles.source="file"',), words=("profiles.file",)
    ),
    "mg-missing-file": Case(
        SCEN,
        "ch8_example1_day",
        ('profiles.source="file"', 'profiles.file="nope.csv"'),
        words=("profiles.file", "not found"),
    ),
    "mg-file-fifo": Case(
        SCEN,
        "ch8-here",
        (*FROM_FILE, 'profiles.file="pipe.csv"'),
        words=("profiles.file", "pipe.csv", "FIFO"),
    ),
    "mg-file-directory": Case(
        SCEN, "ch8-here", (*FROM_FILE, 'profiles.file="sub"'), words=("profiles.file", "directory")
    ),
    "mg-file-binary": Case(
        SCEN,
        "ch8-here",
        (*FROM_FILE, 'profiles.file="blob.csv"'),
        words=("profiles.file", "not UTF-8"),
    ),
    "mg-file-loop": Case(
        SCEN,
        "ch8-here",
        (*FROM_FILE, 'profiles.file="loop.toml"'),
        words=("profiles.file", "link loop"),
    ),
    "mg-dt-above-duration-2": Case(
        SCEN,
        "ch8_example1_day",
        ("simulation.dt_s=600", "simulation.duration_s=300"),
        words=("simulation.dt_s", "simulation.duration_s", "at least one"),
    ),
    "mg-absurd": Case(
        SCEN,
        "ch8_example1_day",
        ("simulation.duration_s=1e12",),
        words=("simulation.duration_s", "31536000"),
    ),
    "mg-trace-too-big": Case(
        SCEN,
        "ch8_example1_day",
        ("simulation.duration_s=31536000",),
        words=("simulation.duration_s", "GiB", "simulation.dt_s"),
    ),
    "mg-converter-trace-too-big": Case(
        SCEN,
        "ch8_example3_converter",
        ("simulation.duration_s=86400",),
        words=("simulation.duration_s", "GiB", "simulation.record_every"),
    ),
    "mg-window-fills-the-step": Case(
        SCEN,
        "ch8_example1_day",
        ("grid.signalling_window_s=1.0",),
        words=("grid.signalling_window_s", "simulation.dt_s"),
    ),
    "mg-sensor-range": Case(
        SCEN,
        "ch8_example1_day",
        ("sensors.enabled=true", "sensors.voltage_full_scale_v=40"),
        words=("sensors.voltage_full_scale_v", "grid.v_nom_v"),
    ),
    "mg-bool": Case(
        SCEN,
        "ch8_example1_day",
        ("sensors.current_noise_a=true",),
        words=("sensors.current_noise_a", "true/false"),
    ),
    "mg-bits": Case(SCEN, "ch8_example1_day", ("sensors.bits=40",), words=("sensors.bits", "24")),
    "mg-gain-10": Case(
        SCEN,
        "ch8_example2_mode4",
        (
            "grid.batteries.capacity_ah=[10,20,30,40,50,60,70,80,90,100]",
            "grid.batteries.soc0=[0.5,0.5,0.5,0.5,0.5,0.5,0.5,0.5,0.5,0.5]",
            "consensus.gain=0.2",
        ),
        words=("consensus.gain", "0.1111"),
    ),
    "mg-gain-word": Case(
        SCEN,
        "ch8_example1_day",
        ('consensus.gain="big"',),
        words=('consensus.gain: must be a number > 0 or "auto"',),
    ),
    "mg-enabled-number": Case(
        SCEN,
        "ch8_example1_day",
        ("voltage_regulation.enabled=1",),
        words=('voltage_regulation.enabled: must be true, false or "auto", got 1',),
    ),
    "grid-rule-5": Case(
        SCEN,
        "ch7_grid_n9",
        ("grid.cells=[[0,0],[-1,0],[-1,1]]",),
        words=("grid.cells", "missing (0, 1)", "rule 5"),
    ),
    "grid-kp-zero": Case(SCEN, "ch7_grid_n9", ("grid.kp=0",), words=("grid.kp", "greater than 0")),
    "grid-kd-negative": Case(
        SCEN, "ch7_grid_n9", ("grid.kd=-1",), words=("grid.kd", "greater than 0")
    ),
    "grid-m-zero": Case(
        SCEN, "ch7_grid_n9", ("grid.m_mps=0",), words=("grid.m_mps", "[0.01, 20] m/s")
    ),
    "grid-gamma-negative": Case(
        SCEN,
        "ch7_grid_n9",
        ("grid.gamma_m=-0.5",),
        words=("grid.gamma_m", "[0, 10000] m"),
    ),
    "grid-random-start-separation": Case(
        SCEN,
        "ch7_grid_n9",
        ("grid.start=random", "grid.start_min_separation_m=3"),
        words=("start_min_separation_m",),
    ),
    "grid-random-box-too-small": Case(
        SCEN,
        "ch7_grid_n9",
        ("grid.start=random", "grid.start_box_m=5"),
        words=("grid.start_box_m",),
    ),
    "grid-unknown-corner-rule": Case(
        SCEN, "ch7_grid_n9", ("grid.corner_rule=wild",), words=("grid.corner_rule",)
    ),
    # ---- ch. 6 event-triggered DMPC
    "et-epsilon-one": Case(SCEN, CH6, ("comm.epsilon=1",), words=("comm.epsilon", "[0, 0.99]")),
    "et-epsilon-negative": Case(
        SCEN, CH6, ("comm.epsilon=-0.1",), words=("comm.epsilon", "[0, 0.99]")
    ),
    "et-t-max-zero": Case(SCEN, CH6, ("comm.t_max=0",), words=("comm.t_max",)),
    "et-horizon-zero": Case(SCEN, CH6, ("nmpc.horizon=0",), words=("nmpc.horizon",)),
    "et-one-agent": Case(SCEN, CH6, ("swarm.n_agents=1",), words=("swarm.n_agents",)),
    "et-tau-negative": Case(SCEN, CH6, ("nmpc.tau_s=-0.3",), words=("nmpc.tau_s", "[0.01, 10]")),
    "et-weight-negative": Case(SCEN, CH6, ("nmpc.weights.q_p=-1",), words=("nmpc.weights.q_p",)),
    "et-unknown-protocol": Case(
        SCEN, CH6, ('comm.protocol="gossip"',), words=("comm.protocol", "gossip")
    ),
    "et-loss-one": Case(SCEN, CH6, ("comm.loss=1",), words=("comm.loss", "less than 1")),
    "et-delay-negative": Case(SCEN, CH6, ("comm.delay_steps=-1",), words=("comm.delay_steps",)),
    "et-period-zero": Case(SCEN, CH6, ("comm.period=0",), words=("comm.period",)),
    "et-feedforward-not-a-bool": Case(
        SCEN, CH6, ("formation.feedforward=1",), words=("formation.feedforward",)
    ),
    "et-start-margin-negative": Case(
        SCEN, CH6, ("swarm.start_margin_m=-0.1",), words=("swarm.start_margin_m", "[0, 10] m")
    ),
    "et-padding-unknown": Case(
        SCEN, CH6, ('comm.padding="linear"',), words=("comm.padding", "hold", "extrapolate")
    ),
    "et-path-faster-than-v-max": Case(
        SCEN, CH6, ("path.speed_mps=1.5",), words=("path.speed_mps", "nmpc.v_max_mps")
    ),
    "et-spacing-inside-safety": Case(
        SCEN, CH6, ("formation.spacing_m=1.5",), words=("formation.spacing_m", "nmpc.d_safe_m")
    ),
    "et-b-max-below-b-min": Case(
        SCEN, CH6, ("bandwidth.b_max=0.1",), words=("bandwidth.b_max", "b_min")
    ),
    "et-acados-not-installed": Case(
        SCEN, CH6, ('nmpc.backend="acados"',), words=("nmpc.backend", "mascot[acados]")
    ),
    "et-area-two-vertices": Case(
        SCEN, CH6, ("area.vertices=[[0,0],[20,0]]",), words=("area.vertices", "at least 3", "got 2")
    ),
    # The lane at y = margin = 5 m needs its vertical +-5 m in the triangle: only the apex.
    "et-area-too-small-for-a-lane": Case(
        SCEN,
        CH6,
        ("area.vertices=[[0,0],[20,0],[10,10]]",),
        words=("area.vertices", "no length", "path.lane_spacing_m"),
    ),
    # ---- ch. 5: the online coverage planner
    "ch5-non-convex": Case(
        SCEN,
        CH5,
        ("area.vertices=[[0,0],[60,0],[60,60],[30,20],[0,60]]",),
        words=("area.vertices", "not convex"),
    ),  # fmt: skip
    "ch5-self-intersecting": Case(
        SCEN,
        CH5,
        ("area.vertices=[[0,0],[60,60],[60,0],[0,60]]",),
        words=("area.vertices", "self-intersecting"),
    ),  # fmt: skip
    "ch5-two-vertices": Case(
        SCEN, CH5, ("area.vertices=[[0,0],[60,0]]",), words=("area.vertices", "at least 3")
    ),  # fmt: skip
    "ch5-no-horizontal-bottom": Case(
        SCEN,
        CH5,
        ("area.vertices=[[30,0],[60,30],[30,60],[0,30]]",),
        words=("area.vertices", "lowest edge is not horizontal"),
    ),  # fmt: skip
    "ch5-smaller-than-a-footprint": Case(
        SCEN,
        CH5,
        ("area.vertices=[[0,0],[8,0],[8,8],[0,8]]",),
        words=("area.vertices", "smaller than one footprint"),
    ),  # fmt: skip
    "ch5-thresholds-crossed": Case(
        SCEN, CH5, ("planner.l_thr_pct=60", "planner.h_thr_pct=20"), words=("planner.l_thr_pct",)
    ),  # fmt: skip
    "ch5-dx-zero": Case(SCEN, CH5, ("planner.dx_max_m=0",), words=("planner.dx_max_m",)),
    "ch5-dy-negative": Case(SCEN, CH5, ("planner.dy_max_m=-0.1",), words=("planner.dy_max_m",)),
    "ch5-path-key": Case(SCEN, CH5, ('path.kind="sine"',), words=("path", "unknown key")),
    # ---- comparisons
    "cmp-duplicate-labels": Case(
        ("compare", "validate"), ("dup.toml", DUPLICATE_LABELS), words=("label", "grid")
    ),  # fmt: skip
    "cmp-label-slug-clash": Case(
        ("compare", "validate"), ("clash.toml", SLUG_CLASH), words=("label", "same run folder")
    ),  # fmt: skip
    "cmp-one-run": Case(("compare", "validate"), ("one.toml", ONE_RUN), words=("runs",)),
    "cmp-not-the-same": Case(
        ("compare", "validate"), ("same.toml", NOT_THE_SAME), words=("same", "path")
    ),  # fmt: skip
    "cmp-missing-scenario": Case(
        ("compare", "validate"), ("m.toml", MISSING_RUN), words=("runs[0]", "nope.toml")
    ),  # fmt: skip
    "cmp-set-nowhere": Case(
        ("compare", "validate"),
        CMP,
        ("batteries.gain=1",),
        words=("--set batteries.gain", "no run"),
    ),  # fmt: skip
    "cmp-bad-run-key": Case(
        ("compare", "validate"), CMP, ("grid.gamma_m=-1",), words=("grid.gamma_m",)
    ),  # fmt: skip
    "cmp-not-a-comparison": Case(("compare",), CH4, words=("not a comparison file",)),
    # ---- output folders (checked before the simulation)
    "out-is-a-file": Case(("run",), CH4, args=("--out", "f.txt"), words=("--out", "is a file")),
    "out-under-a-file": Case(("run",), CH4, args=("--out", "f.txt/run"), words=("lies under",)),
    "out-unwritable": Case(("run",), CH4, args=("--out", "/proc/mascot"), words=("cannot write",)),
    "out-user-folder": Case(("run",), CH4, args=("--out", "mine"), words=("did not write",)),
    "out-cwd": Case(("run",), CH4, args=("--out", ".", "--overwrite"), words=("never replaces",)),
    "out-parent": Case(
        ("run",), CH4, args=("--out", "..", "--overwrite"), words=("never replaces",)
    ),  # fmt: skip
    "cmp-out-user-folder": Case(
        ("compare",), CMP, args=("--out", "mine"), words=("did not write",)
    ),  # fmt: skip
    # ---- sweeps (every run's scenario is checked before the first run) and engines
    "sweep-not-a-sweep": Case(("sweep",), CH4, words=("not a sweep file",)),
    "sweep-to-run": Case(("run",), ("s.toml", sweep_file()), words=("mascot sweep",)),
    "sweep-unknown-key": Case(SWEEP_CMDS, ("s.toml", sweep_file("sedes = 3")), words=("sedes",)),
    "sweep-missing-base": Case(
        SWEEP_FILE, ("s.toml", sweep_file(top='base = "nope"')), words=("base",)
    ),  # fmt: skip
    "sweep-vary-unknown-key": Case(
        SWEEP_FILE,
        ("s.toml", sweep_file(vary="grid.c_bus_ff = [0.02]")),
        words=("grid.c_bus_ff", "unknown key", "p0_run0"),
    ),  # fmt: skip
    "sweep-vary-out-of-range": Case(
        SWEEP_CMDS,
        ("s.toml", sweep_file(vary="sensors.bits = [12, 40]")),
        words=("sensors.bits", "40", "p1_run0"),
    ),  # fmt: skip
    "sweep-vary-not-a-list": Case(
        SWEEP_FILE, ("s.toml", sweep_file(vary="sensors.bits = 12")), words=("vary.sensors.bits",)
    ),  # fmt: skip
    "sweep-vary-seed": Case(
        SWEEP_FILE, ("s.toml", sweep_file(vary="seed = [1, 2]")), words=("vary.seed", "seeds")
    ),  # fmt: skip
    "sweep-set-and-vary": Case(
        SWEEP_FILE,
        ("s.toml", sweep_file(tables="[set]\nsensors.bits = 12\n")),
        words=("set.sensors.bits", "[vary]"),
    ),  # fmt: skip
    "sweep-cli-set-varied": Case(
        SWEEP_CMDS, "ch8_sensor_sweep", ("sensors.bits=12",), words=("--set sensors.bits",)
    ),  # fmt: skip
    "sweep-out-user-folder": Case(
        ("sweep",), "ch8_sensor_sweep", args=("--out", "mine"), words=("did not write",)
    ),  # fmt: skip
    "sweep-unknown-engine": Case(
        ("sweep ch8_sensor_sweep --engine spark --out s",), words=("--engine", "spark")
    ),  # fmt: skip
    "sweep-jobs-zero": Case(("sweep ch8_sensor_sweep --jobs 0 --out s",), words=("--jobs",)),
    "sweep-unreachable": Case((f"sweep ch8_sensor_sweep {UNREACHABLE} --out s",), words=("dask",)),
    "sweep-dask-no-address": Case(
        ("sweep ch8_sensor_sweep --engine dask --out s",), words=("--address",)
    ),  # fmt: skip
    "sweep-address-local": Case(
        ("sweep ch8_sensor_sweep --address tcp://127.0.0.1:1 --out s",), words=("--address",)
    ),  # fmt: skip
    "reproduce-unknown-engine": Case(
        ("reproduce ch8 --engine spark --out rep",), words=("--engine",)
    ),
    "reproduce-unreachable": Case((f"reproduce ch8 {UNREACHABLE} --out rep",), words=("dask",)),
    # ---- other commands and usage errors
    "reproduce-unknown": Case(("reproduce ch99",), words=("study", "ch99", "ch4")),
    "reproduce-out-file": Case(("reproduce ch8 --out f.txt",), words=("--out", "is a file")),
    "reproduce-user-folder": Case(("reproduce ch8 --out mine",), words=("did not write",)),
    "reproduce-jobs-zero": Case(("reproduce ch8 --jobs 0",), words=("--jobs",)),
    "reproduce-docs-missing": Case(("reproduce ch8 --docs nodocs --out rep",), words=("--docs",)),
    "run-unknown-option": Case(("run ch4_sine_n5 --frobnicate",), words=("--frobnicate",)),
    "run-no-scenario": Case(("run",), words=("scenario",)),
    "validate-no-scenario": Case(("validate",), words=("scenario",)),
    "list-extra-argument": Case(("list extra",), words=("extra",)),
    "bench-unknown-option": Case(("bench --fast",), words=("--fast",)),
    "unknown-command": Case(("fly ch4_sine_n5",), words=("fly",)),
}


def _prepare(tmp_path: Path, target) -> str | None:
    """Create what the case needs in tmp_path; return the scenario argument."""
    (tmp_path / "f.txt").write_text("a file")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.pdf").write_bytes(b"%PDF")
    if target is None:
        return None
    if target == "missing":
        return "missing.toml"
    if target == "dir":
        (tmp_path / "folder.toml").mkdir()
        return "folder.toml"
    special = {"fifo": "pipe.toml", "loop": "loop.toml", "gone": "gone.toml"}
    if target in special or target == "ch8-here":
        # Files that are not regular files, and data files a scenario here points at.
        os.mkfifo(tmp_path / "pipe.toml")
        os.mkfifo(tmp_path / "pipe.csv")
        (tmp_path / "loop.toml").symlink_to("loop.toml")
        (tmp_path / "gone.toml").symlink_to("nowhere.toml")
        (tmp_path / "blob.csv").write_bytes(b"time_s,demand_a\n\xff\xfe0,1\n")
        (tmp_path / "sub").mkdir()
    if target in special:
        return special[target]
    if target == "ch8-here":
        shutil.copy(EXPERIMENTS_DIR / f"{CH8}.toml", tmp_path / "day.toml")
        return "day.toml"
    if target == "large":  # a valid file, larger than any scenario (a road of 400,000 points)
        points = ", ".join(f"[{i}.0, 25.0]" for i in range(400_000))
        (tmp_path / "huge.toml").write_text(
            f'kind = "swarm"\n[path]\nkind = "road"\nwaypoints_m = [{points}]\n'
        )
        return "huge.toml"
    if isinstance(target, tuple):
        name, content = target
        path = tmp_path / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content.format(ch7=EXPERIMENTS_DIR / "ch7_grid_n9.toml"))
        return name
    return target


def _argv(command: str, scenario: str | None, case: Case) -> list[str]:
    if scenario is None:
        return command.split()  # a raw command line
    sets = [a for item in case.sets for a in ("--set", item)]
    if command == "validate":
        return ["validate", scenario, *sets]
    if command in ("run", "compare", "sweep"):
        out = [] if "--out" in case.args else ["--out", "out"]
        return [command, scenario, *out, "--quiet", *sets, *case.args]
    raise AssertionError(f"unknown command {command!r}")


def _tree(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")}


PARAMS = [
    pytest.param(case, command, id=f"{name}[{command.split()[0]}]")
    for name, case in CASES.items()
    for command in case.commands
]


def test_the_corpus_is_large_and_covers_every_command_and_kind():
    commands = {c.split()[0] for case in CASES.values() for c in case.commands}
    assert {"run", "validate", "compare", "reproduce", "sweep", "list", "bench"} <= commands
    kinds = {case.target for case in CASES.values()}
    assert {CH4, CH5, CH6, CH7, CH8, CMP} <= kinds
    assert len(CASES) >= 60


# Cases that read a FIFO if a check is missing run as a process, whose timeout ends a hang.
BLOCKING = ("fifo", "ch8-here")


@pytest.mark.parametrize(("case", "command"), PARAMS)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(
    mascot, mascot_here, tmp_path, case, command
):
    scenario = _prepare(tmp_path, case.target)
    before = _tree(tmp_path)
    run = mascot if case.target in BLOCKING else mascot_here
    proc = run(*_argv(command, scenario, case), cwd=tmp_path)
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert proc.stdout.strip() == ""
    line = proc.stderr.strip()
    assert "\n" not in line and line.startswith("error:"), line
    for word in case.words:
        assert word in line, f"{word!r} not named in: {line}"
    assert _tree(tmp_path) == before, f"written: {_tree(tmp_path) - before}"
    assert os.access(tmp_path, os.W_OK)


SAMPLE = ("missing-file", "binary-file", "unknown-command", "bench-unknown-option")


@pytest.mark.parametrize("name", SAMPLE)
def test_the_console_script_refuses_alike(mascot, mascot_here, tmp_path, name):
    """The installed script and the in-process command line print the same line and exit
    with the same code (so the in-process table stands for the script)."""
    case = CASES[name]
    scenario = _prepare(tmp_path, case.target)
    argv = _argv(case.commands[0], scenario, case)
    there, here = mascot(*argv, cwd=tmp_path), mascot_here(*argv, cwd=tmp_path)
    assert there.returncode == here.returncode == 2
    assert there.stderr.strip() == here.stderr.strip() != ""
    assert there.stdout == here.stdout == ""
