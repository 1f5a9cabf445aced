"""The ranges of the ch. 6 event-triggered DMPC scenario (`systems/et_dmpc/schema.py`), its
checks of the sample time against the model, of the lawnmower's size and of the run's length
(`systems/et_dmpc/build.py`): an extreme value is one `error:` line naming the key, from
`mascot validate` and `mascot run` alike (exit 2, no traceback, no warning, nothing written),
before any work."""

from __future__ import annotations

import re
import typing
from pathlib import Path

import pytest

from mascot.errors import ConfigError
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.scenarios.loading import load_as
from mascot.scenarios.schema import range_of
from mascot.systems.et_dmpc.build import (
    MAX_PATH_SAMPLES,
    check_scenario,
    lawnmower_samples,
    leader_reference,
)
from mascot.systems.et_dmpc.schema import EtDmpcScenario

CH6 = "ch6_expA_n5"
HUGE_INT = str(10**30)
FIG = ('path.kind="figure_eight"',)

# name -> (--set values, words the error line must hold)
CASES = {
    # the listed cases
    "settle-overflow": (("simulation.settle_s=1e308",), ("simulation.settle_s", "[0, 3600] s")),
    "jitter-overflow": (
        ("swarm.initial_jitter_m=1e308",),
        ("swarm.initial_jitter_m", "[0, 100] m"),
    ),
    "delay-huge": (("comm.delay_steps=1000000000",), ("comm.delay_steps",)),
    "delay-past-the-longest-plan": (("comm.delay_steps=101",), ("comm.delay_steps", "[0, 100]")),
    "jitter-steps-past-the-longest-plan": (
        ("comm.jitter_steps=101",),
        ("comm.jitter_steps", "[0, 100]"),
    ),
    # the sample time, against the model and the safety distance
    "ts-tiny": (("simulation.ts_s=1e-308",), ("simulation.ts_s", "[0.001, 1] s")),
    "ts-unstable-rk4": (("simulation.ts_s=1",), ("nmpc.tau_s", "2.78", "tau_s > 0.36 s")),
    "tau-tiny": (("nmpc.tau_s=1e-308",), ("nmpc.tau_s", "[0.01, 10] s")),
    "ts-agents-pass-between-samples": (
        ("simulation.ts_s=0.9", "nmpc.tau_s=1"),
        ("simulation.ts_s", "nmpc.d_safe_m = 2 m", "ts_s < 0.707 s"),
    ),
    # sizes: the lawnmower's samples, the run's steps
    "speed-tiny": (("path.speed_mps=1e-308",), ("path.speed_mps", "[0.001, 20] m/s")),
    "lawnmower-over-budget": (
        ("area.width_m=10000", "path.lane_spacing_m=0.1"),
        ("path.lane_spacing_m", "100 lanes", "2e+07 samples", "lane_spacing_m >= 3.34 m"),
    ),
    "area-overflow": (("area.width_m=1e308",), ("area.width_m", "[1, 10000] m")),
    "vertices-overflow": (
        ("area.vertices=[[0,0],[1e308,0],[1e308,1e308],[0,1e308]]",),
        ("area.vertices", "[-10000, 10000] m"),
    ),
    "run-too-long-slow-leader": (
        ("path.speed_mps=0.001", "simulation.ts_s=0.01"),
        ("path.speed_mps", "2,000,000 steps"),
    ),
    "run-too-long-laps": (
        (*FIG, "path.laps=100", "path.speed_mps=0.01", "simulation.ts_s=0.01"),
        ("path.laps", "2,000,000 steps"),
    ),
    "run-too-long-settling": (
        ("simulation.settle_s=3600", "simulation.ts_s=0.001"),
        ("simulation.settle_s", "2,000,000 steps"),
    ),
    # the rest of the sections
    "spacing-overflow": (("formation.spacing_m=1e308",), ("formation.spacing_m", "(0, 100] m")),
    "sigma-tiny": (
        ("bandwidth.hotspots=[{x_m=5, y_m=15, peak=1, sigma_m=1e-308}]",),
        ("bandwidth.hotspots.0.sigma_m", "[0.01, 10000] m"),
    ),
    "horizon-huge-int": ((f"nmpc.horizon={HUGE_INT}",), ("nmpc.horizon", "[1, 50] steps")),
    "weight-overflow": (("nmpc.weights.w_bw=1e308",), ("nmpc.weights.w_bw", "[0, 1e+06]")),
    "epsilon-one": (("comm.epsilon=1",), ("comm.epsilon", "[0, 0.99]")),
    "t-max-huge-int": ((f"comm.t_max={HUGE_INT}",), ("comm.t_max", "[1, 1000] steps")),
}

PARAMS = [
    pytest.param(sets, words, command, id=f"{name}[{command}]")
    for name, (sets, words) in CASES.items()
    for command in ("validate", "run")
]


@pytest.mark.parametrize(("sets", "words", "command"), PARAMS)
def test_out_of_range_is_one_line_exit_2_and_writes_nothing(
    refuses, tmp_path, sets, words, command
):
    refuses(command, CH6, sets, words, tmp_path)


def _ch6(*sets: str, name: str = CH6) -> EtDmpcScenario:
    return load_as(EtDmpcScenario, EXPERIMENTS_DIR / f"{name}.toml", list(sets))


def test_every_number_of_the_scenario_has_a_range():
    """Every numeric key of the ch. 6 model (both path kinds, the hotspots) is a `Range`, but
    the vertices (a list of ranged coordinates) and the shared `comm.loss`, the thesis' [0, 1)."""
    from pydantic import BaseModel

    from mascot.systems.et_dmpc.schema import HotspotConfig

    def numbers(model, prefix=""):
        for name, field in model.model_fields.items():
            args = typing.get_args(field.annotation) or (field.annotation,)
            subs = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
            for sub in subs:
                yield from numbers(sub, f"{prefix}{name}.")
            if not subs and re.search(r"\b(float|int)\b", str(field.annotation)):
                yield f"{prefix}{name}", field

    keys = dict(numbers(EtDmpcScenario)) | dict(numbers(HotspotConfig, "bandwidth.hotspots."))
    assert len(keys) > 55
    missing = sorted(k for k, f in keys.items() if range_of(f) is None)
    assert missing == ["area.vertices", "comm.loss"]


def test_the_lawnmower_budget_bounds_the_samples_built():
    """The count made before anything is built is an upper bound of the samples the path has,
    and the lane spacing the message names fits the budget."""
    for sets in [(), ("area.width_m=1000", "path.lane_spacing_m=2"), ("path.margin_m=50",)]:
        sc = _ch6(*sets)
        built = len(leader_reference(sc).path.xy)
        bound = lawnmower_samples(sc, sc.path.lane_spacing_m)[1]
        assert built <= bound <= 1.2 * built + 1000, sets
    with pytest.raises(ConfigError, match=r"lane_spacing_m >= 3\.34 m") as err:
        check_scenario(_ch6("area.width_m=10000", "path.lane_spacing_m=0.1"))
    assert str(err.value).startswith("path.lane_spacing_m: ")
    sc = _ch6("area.width_m=10000", "path.lane_spacing_m=3.34")
    assert lawnmower_samples(sc, 3.34)[1] <= MAX_PATH_SAMPLES


def test_the_shipped_scenarios_and_the_thesis_values_are_inside_the_ranges():
    for name in ("ch6_expA_n5", "ch6_expB_n5", "ch6_expC_n5"):
        check_scenario(_ch6(name=name))
    # Table 6.2 and the study's settings (epsilon up to 0.3, N up to 64, delay 1, period 20).
    _ch6("comm.epsilon=0.3", "swarm.n_agents=64", "comm.radius_m=6.0", "comm.delay_steps=1")
    _ch6('comm.protocol="periodic"', "comm.period=20", "comm.loss=0.2", "comm.jitter_steps=2")
    _ch6(*FIG, "path.speed_mps=0.01", "path.laps=0.002", "swarm.initial_jitter_m=0")


@pytest.mark.parametrize(
    "sets",
    [
        # the fastest loop and the slowest lag the RK4 step allows, the largest delays
        ("simulation.ts_s=0.001", "nmpc.tau_s=10", "comm.delay_steps=100", "comm.jitter_steps=100"),
        # the largest formation, jitter and weights, the widest camera
        (
            'formation.spacing="fov"', "formation.fov_deg=170", "formation.overlap_pct=95",
            "formation.spacing_m=100", "nmpc.d_safe_m=99", "swarm.initial_jitter_m=100",
            "nmpc.weights.w_bw=1e6", "nmpc.collision_l1=1e6", "nmpc.collision_l2=1e6",
        ),
        # the smallest weights, hotspot, regulariser and the largest bandwidths and thresholds
        (
            "nmpc.weights.r=1e-6", "nmpc.weights.q_p=0", "nmpc.weights.s=0", "comm.delta=1e-12",
            "bandwidth.hotspots=[{x_m=-1e4, y_m=1e4, peak=1000, sigma_m=0.01}]",
            "bandwidth.base=1000", "bandwidth.b_max=1000", "comm.epsilon=0.99",
            "comm.t_max=1000", "nmpc.alpha=10", "nmpc.scale_l_m=100", "nmpc.alpha_b=10",
        ),
    ],
    ids=["fast-loop-slow-lag-delays", "largest-formation", "smallest-weights-largest-bitrates"],
)  # fmt: skip
def test_accepted_extremes_run_without_warnings_or_nan(mascot_here, tmp_path, sets):
    args = [a for item in (*FIG, "path.laps=0.005", "simulation.settle_s=0.2", *sets)
            for a in ("--set", item)]  # fmt: skip
    proc = mascot_here("run", CH6, "--out", "out", "--quiet", "--no-plots", *args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "warning" not in proc.stderr.lower() and "Traceback" not in proc.stderr, proc.stderr
    text = (Path(tmp_path) / "out" / "metrics.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
