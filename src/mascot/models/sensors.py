"""Measurement model of the microgrid controller's sensors (beyond the thesis, ch. 8).

The thesis' DC-bus signalling (Sec. 8.1.3) estimates the load from the bus voltage change and
the measured source currents, "assuming an ideal controller". With exact readings that
estimate inverts the very equation the plant integrates, so it is exact and the signalling is
never tested. This module gives the controller realistic readings:

    reading = quantise(x + offset + noise)

- quantise: a `bits`-bit converter over [lo, hi] (mid-tread: codes 0 .. 2^bits - 1, value
  lo + code * LSB, LSB = (hi - lo) / 2^bits); outside the range the reading saturates at the
  first or last code. Bus voltage over [0, `voltage_full_scale_v`], currents over
  [-`current_full_scale_a`, +`current_full_scale_a`] (a current of exactly 0 reads 0).
- offset: one constant per sensor, drawn N(0, offset^2) once per run (calibration residue).
- noise: white Gaussian, N(0, noise^2), a fresh draw for every reading.

Defaults (scenario section `[sensors]`, `systems.microgrid.schema.Sensors`): 12 bits over
0..60 V (LSB 14.6 mV) with 5 mV noise and 30 mV offsets (0.05 % of full scale); currents over
+-25 A (LSB 12.2 mA) with 10 mA noise and 20 mA offsets, the order of a calibrated shunt or
closed-loop Hall sensor with a 12-bit ADC.

Randomness is explicit: `SensorNoise` draws from a `numpy.random.Generator` built from a
`SeedSequence` child of the scenario seed (so the sensor draws never share a stream with the
seeded profiles); the compiled loops only read pre-drawn arrays. Same seed, same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["SensorNoise", "SensorParams", "quantise", "sensor_read"]


@dataclass(frozen=True)
class SensorParams:
    """Sensor parameters, SI units (scenario section `[sensors]`, docs/scenarios.md).

    Attributes
    ----------
    bits : resolution of the converters (voltage and currents)
    voltage_full_scale_v : V, the voltage sensor reads [0, voltage_full_scale_v]
    voltage_noise_v : V, standard deviation of the noise of one voltage reading
    voltage_offset_v : V, standard deviation of the voltage sensor's constant offset
    current_full_scale_a : A, the current sensors read [-full scale, +full scale]
    current_noise_a : A, standard deviation of the noise of one current reading
    current_offset_a : A, standard deviation of each current sensor's constant offset
    """

    bits: int
    voltage_full_scale_v: float
    voltage_noise_v: float
    voltage_offset_v: float
    current_full_scale_a: float
    current_noise_a: float
    current_offset_a: float

    @property
    def top_code(self) -> int:
        """Largest code, 2^bits - 1."""
        return 2**self.bits - 1

    @property
    def voltage_lsb_v(self) -> float:
        """V, one step of the voltage converter (14.6 mV for 12 bits over 60 V)."""
        return self.voltage_full_scale_v / 2**self.bits

    @property
    def current_lsb_a(self) -> float:
        """A, one step of a current converter (12.2 mA for 12 bits over +-25 A)."""
        return 2.0 * self.current_full_scale_a / 2**self.bits

    def quantiser(self) -> tuple[float, float, float, float, int]:
        """(voltage lo V, voltage LSB V, current lo A, current LSB A, top code) for the loops."""
        return (
            0.0,
            self.voltage_lsb_v,
            -self.current_full_scale_a,
            self.current_lsb_a,
            self.top_code,
        )


@njit(cache=True)
def sensor_read(x: float, error: float, lo: float, lsb: float, top: int) -> float:
    """One reading of the value x: quantise(x + error) with `error` = offset + noise.

    Mid-tread quantiser with codes 0..top: lo + lsb * clip(round((x + error - lo) / lsb)).
    Compiled with numba; the loops of `mascot.systems.microgrid.loops` call it.
    """
    code = math.floor((x + error - lo) / lsb + 0.5)
    if code < 0.0:
        code = 0.0
    elif code > top:
        code = float(top)
    return lo + code * lsb


def quantise(x: np.ndarray | float, lo: float, lsb: float, top: int) -> np.ndarray:
    """NumPy twin of `sensor_read` without error: the reading of exact values x."""
    code = np.clip(np.floor((np.asarray(x, dtype=float) - lo) / lsb + 0.5), 0, top)
    return lo + code * lsb


class SensorNoise:
    """Seeded offsets and noise of one voltage sensor and `n_currents` current sensors.

    Channel order everywhere: [bus voltage, current sensors in the caller's order]. The
    offsets are drawn first (once), then `block` draws the noise of consecutive readings, so
    a run that asks for its readings in the same blocks gets the same numbers.

    Parameters
    ----------
    params : sensor parameters
    n_currents : number of current sensors (sources then batteries in the microgrid loops)
    seed : the scenario seed; the stream is the first `SeedSequence(seed).spawn` child
    """

    def __init__(self, params: SensorParams, n_currents: int, seed: int) -> None:
        self.params = params
        self.n_currents = int(n_currents)
        child = np.random.SeedSequence(seed).spawn(1)[0]
        self._rng = np.random.default_rng(child)
        scale = np.full(1 + self.n_currents, params.current_offset_a)
        scale[0] = params.voltage_offset_v
        #: (1 + n_currents,) constant offsets, V then A
        self.offsets = self._rng.standard_normal(1 + self.n_currents) * scale
        self._noise_scale = np.full(1 + self.n_currents, params.current_noise_a)
        self._noise_scale[0] = params.voltage_noise_v

    def block(self, rows: int, voltage_readings: int = 1) -> np.ndarray:
        """Noise of `rows` consecutive sampling instants, (rows, voltage_readings + n_currents).

        Each row holds `voltage_readings` voltage-noise values, then one per current sensor.
        """
        scale = np.concatenate(
            [np.full(voltage_readings, self._noise_scale[0]), self._noise_scale[1:]]
        )
        cols = voltage_readings + self.n_currents
        return np.ascontiguousarray(self._rng.standard_normal((rows, cols)) * scale)
