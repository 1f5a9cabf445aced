"""The microgrid result's trace.npz: a round trip through `NpzTrace`, and traces written before
the result recorded its consensus tolerance and current loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mascot.controllers.pi import THESIS_PI_GAINS
from mascot.models.converter import FAST_FILTER
from mascot.systems.microgrid.result import MicrogridResult, from_record, to_record

T, N, M = 7, 2, 3


def result(**changes) -> MicrogridResult:
    rng = np.random.default_rng(0)
    fields = {
        "time": np.arange(T) * 1e-3,
        "soc": rng.uniform(0.0, 1.0, (T, N)),
        "v_bus": 48.0 + rng.normal(0.0, 0.1, T),
        "i_batt": rng.normal(0.0, 5.0, (T, N)),
        "i_ref": rng.normal(0.0, 5.0, (T, N)),
        "i_res": rng.uniform(0.0, 10.0, (T, M)),
        "available": rng.uniform(0.0, 10.0, (T, M)),
        "load": rng.uniform(0.0, 20.0, T),
        "shed": np.zeros(T),
        "mode": rng.integers(1, 5, T),
        "capacity_ah": np.array([50.0, 100.0]),
        "soc_final": np.array([0.4, 0.6]),
        "dt_s": 1e-3,
        "plant": "converter",
        "v_nom_v": 48.0,
        "totals_duration_s": 0.007,
        "totals_circulating_events": 3,
        "totals_circulating_events_reference": 1,
        "totals_max_residual_a": 0.25,
        "totals_max_dev_v": 0.5,
        "totals_shed_ah": 0.0,
        "totals_curtailed_ah": 1e-6,
        "totals_charge_ah": np.array([1e-5, -2e-5]),
        "totals_mode_time_s": np.array([0.0, 0.001, 0.002, 0.004, 0.0]),
        "totals_load_estimate_error_a": np.array([0.01, 0.02, 0.05]),
        "res_names": ("pv1", "pv2", "wind"),
        "consensus_tolerance": 0.01,
        "converter": to_record(FAST_FILTER),
        "pi_gains": to_record(THESIS_PI_GAINS),
    }
    fields.update(changes)
    return MicrogridResult(**fields)


def assert_same(a: MicrogridResult, b: MicrogridResult, skip=()) -> None:
    for name, value in vars(a).items():
        if name in skip:
            continue
        other = getattr(b, name)
        assert type(other) is type(value), name
        if isinstance(value, np.ndarray):
            assert value.dtype == other.dtype and value.tobytes() == other.tobytes(), name
        else:
            assert other == value, name


def test_round_trip_keeps_every_field_and_python_scalars(tmp_path):
    original = result()
    original.save(tmp_path / "trace.npz")
    back = MicrogridResult.read(tmp_path / "trace.npz")
    assert_same(original, back)
    assert back.current_loop() == (FAST_FILTER, THESIS_PI_GAINS)


def test_ideal_converters_record_no_current_loop(tmp_path):
    ideal = result(plant="ideal", converter=np.empty(0), pi_gains=np.empty(0))
    ideal.save(tmp_path / "trace.npz")
    assert MicrogridResult.read(tmp_path / "trace.npz").current_loop() is None


def test_records_give_the_dataclass_back():
    assert from_record(type(FAST_FILTER), to_record(FAST_FILTER)) == FAST_FILTER
    assert from_record(type(FAST_FILTER), np.empty(0)) is None


@pytest.mark.parametrize("res_names", [("pv1", "pv2", "wind"), ()])
def test_trace_written_before_the_settings_were_recorded_reads(tmp_path, res_names):
    """The layout `MicrogridResult.save` wrote before this result held its consensus tolerance
    and current loop: the same keys, without those three."""
    original = result(res_names=res_names)
    data = {k: np.asarray(v) for k, v in vars(original).items()}
    for key in ("consensus_tolerance", "converter", "pi_gains"):
        del data[key]
    data["res_names"] = np.array(res_names, dtype=str)
    np.savez(tmp_path / "trace.npz", **data)
    back = MicrogridResult.read(tmp_path / "trace.npz")
    assert_same(original, back, skip={"consensus_tolerance", "converter", "pi_gains"})
    assert math.isnan(back.consensus_tolerance)
    assert back.current_loop() is None
