"""Sensor model of the microgrid controller (`mascot.models.sensors`): quantisation, noise,
offsets, seeding."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.errors import ConfigError
from mascot.models.sensors import SensorNoise, quantise, sensor_read
from mascot.run.scenarios import parse_scenario
from mascot.systems.microgrid.schema import Sensors

P = Sensors().params()  # the documented defaults
V_LO, V_LSB, I_LO, I_LSB, TOP = P.quantiser()


def test_default_resolution_is_12_bits_over_the_documented_ranges():
    assert V_LSB == pytest.approx(60.0 / 4096)  # 14.6 mV
    assert I_LSB == pytest.approx(50.0 / 4096)  # 12.2 mA over -25..+25 A
    assert TOP == 4095


@settings(max_examples=200, deadline=None)
@given(x=st.floats(0.0, 60.0 - 60.0 / 4096), error=st.floats(-0.5, 0.5))
def test_readings_are_within_half_an_lsb_inside_the_range(x, error):
    """Rounding to the nearest code: a reading is never more than LSB/2 from what was sensed
    (a floor quantiser would be off by up to a whole LSB, 14.6 mV)."""
    sensed = x + error
    reading = sensor_read(x, error, V_LO, V_LSB, TOP)
    if 0.0 <= sensed <= 60.0 - V_LSB:
        assert abs(reading - sensed) <= V_LSB / 2 + 1e-12
    assert quantise(sensed, V_LO, V_LSB, TOP) == pytest.approx(reading, abs=1e-12)  # NumPy twin


def test_zero_current_reads_zero_and_the_range_saturates():
    assert sensor_read(0.0, 0.0, I_LO, I_LSB, TOP) == 0.0  # mid-tread: no offset of its own
    assert sensor_read(1e-3, 0.0, I_LO, I_LSB, TOP) == 0.0  # below LSB/2 = 6.1 mA
    assert sensor_read(7e-3, 0.0, I_LO, I_LSB, TOP) == pytest.approx(I_LSB)
    assert sensor_read(100.0, 0.0, I_LO, I_LSB, TOP) == pytest.approx(25.0 - I_LSB)  # last code
    assert sensor_read(-100.0, 0.0, I_LO, I_LSB, TOP) == -25.0
    assert sensor_read(75.0, 0.0, V_LO, V_LSB, TOP) == pytest.approx(60.0 - V_LSB)
    assert sensor_read(-3.0, 0.0, V_LO, V_LSB, TOP) == 0.0


def test_same_seed_same_draws_and_offsets_have_the_documented_spread():
    a, b, c = SensorNoise(P, 4000, 7), SensorNoise(P, 4000, 7), SensorNoise(P, 4000, 8)
    np.testing.assert_array_equal(a.offsets, b.offsets)
    np.testing.assert_array_equal(a.block(3, voltage_readings=2), b.block(3, voltage_readings=2))
    assert not np.array_equal(a.offsets, c.offsets)
    # 4000 current sensors: the sample std is within 5 % of 20 mA (its own error is ~1.1 %)
    assert np.std(a.offsets[1:]) == pytest.approx(P.current_offset_a, rel=0.05)
    block = SensorNoise(P, 3, 1).block(100_000, voltage_readings=2)
    assert block.shape == (100_000, 5)
    np.testing.assert_allclose(block.std(axis=0), [0.005, 0.005, 0.01, 0.01, 0.01], rtol=0.02)
    assert np.abs(np.corrcoef(block.T) - np.eye(5)).max() < 0.02  # independent readings


def test_sensor_stream_is_not_the_seeded_profiles_stream():
    """The profiles draw from default_rng(seed); the sensors use a SeedSequence child, so the
    two never reuse the same numbers."""
    noise = SensorNoise(replace(P, voltage_offset_v=1.0, current_offset_a=1.0), 3, 0)
    assert not np.allclose(noise.offsets, np.random.default_rng(0).standard_normal(4))


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"bits": True}, "sensors.bits"),
        ({"bits": 0}, "sensors.bits"),
        ({"current_noise_a": -0.01}, "sensors.current_noise_a"),
        ({"voltage_full_scale_v": float("inf")}, "sensors.voltage_full_scale_v"),
    ],
)
def test_bad_parameters_name_their_key(change, key):
    """The scenario validates the sensor section once, at the edge."""
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        parse_scenario({"kind": "microgrid", "sensors": {"enabled": True, **change}})
