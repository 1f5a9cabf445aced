"""Averaged small-signal model of a battery converter, thesis ch. 8, §8.1.4, Eq. (8.15).

Each battery of the 48 V DC microgrid sits behind a bidirectional converter; its duty cycle d
(per unit, in [0, 1]) sets the battery current i (A). The thesis models the converter with

    G(s) = K * 1 / (1 + r_C C s) * 1 / (L C s^2 + (L/R + (r_L + r_C) C) s + (1 + r_L/R))   (8.15)

with K the I_Battery/DutyCycle gain (A per unit duty), L (H) and C (F) the output filter, R (ohm)
the load on the bus and r_L, r_C (ohm) the equivalent series resistances.

ESR factor. In the usual control-to-output transfer function of an LC filter with a lossy
capacitor the ESR term (1 + r_C C s) is a *zero* (numerator). The thesis prints it in the
denominator. We implement it as printed (`esr_zero="denominator"`, the default) and offer the
textbook reading as `esr_zero="numerator"`. With the values used here its corner
1/(2 pi r_C C) is at 3.2 MHz (fast filter) or 32 kHz (slow filter), far above the 500 Hz Nyquist
frequency of the Ts = 1 ms current loop, so the choice barely changes the sampled loop.

Caveat (not modelled): the denominator of (8.15) is that of the buck LC filter's
control-to-*output-voltage* transfer function (to first order in the ESRs). The inductor
(battery-side) current of the same circuit has the same denominator but a zero at
1/((R + r_C) C) in the numerator (66 Hz for the slow filter); with that zero the slow filter
would tolerate K up to ~37 A/unit. We keep (8.15) as printed.

Arguments may be passed by keyword (project convention) or by position.

Large-signal use. G maps duty *deviations* to current deviations. A bidirectional converter
gives zero current at the duty `duty_zero` = d0 (0.5 by default), so in steady state
i = K (d - d0) / (1 + r_L/R) and d in [0, 1] limits the current to
[-K d0, K (1 - d0)] / (1 + r_L/R). The state-space model returned by `discrete_converter_ss`
takes u = d - d0 as input.

The thesis names L, C, R, r_L, r_C and K but gives none of their values (only the PI gains
k_P = 0.001, k_I = 40 and Ts = 1 ms of Example 3 are the thesis'). Every number below is our
choice. Two parameter sets are provided (R = 48 V / 20 A = 2.4 ohm full load, r_L = 10 mohm,
r_C = 5 mohm, K = 25 A/unit duty in both):

* `FAST_FILTER`: L = 10 uH, C = 10 uF. Resonance 1/(2 pi sqrt(LC)) = 15.9 kHz, 32x the Nyquist
  frequency; with damping ratio 0.22 the ringing decays by exp(-21.6) within one 1 ms sample,
  so the sampled plant is a pure gain with one sample of delay. With this plant and the thesis'
  backward-Euler PI (k_P = 0.001, k_I = 40) the closed-loop characteristic polynomial is about
  z^2 + (K'(k_P + k_I Ts) - 1) z - K' k_P (K' the DC gain), which is near deadbeat for
  K' = 1/(k_P + k_I Ts) = 24.4 A/unit; K = 25 is this round value (K' = 24.9) and gives the
  thesis' "tracks the reference within 5 samples" (3 samples to 2 %; any K in ~14-34 A/unit
  settles within 5 samples, the loop is stable up to K = 47.8 A/unit). Such a small filter needs a
  switching frequency of a few hundred kHz for the averaged model to hold.
* `SLOW_FILTER`: L = 1 mH, C = 1 mF, same K, R and ESRs. Resonance 159 Hz, i.e. only
  ~6 samples per period: the ringing decays by just exp(-0.22) per sample, so the plant is far
  from a delayed gain. With the thesis PI this loop is unstable for K above ~10.8 A/unit (at the
  full-load R = 2.4 ohm; lighter loads damp the resonance less: ~5.6 A/unit at 4.8 ohm, ~0.4 at
  no load), so with K = 25 it is unstable, and at no stable K does it settle within 5 samples
  (best: 22 samples at K ~ 4.3 A/unit). See `mascot.controllers.current_loop.loop_analysis`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg

from mascot.errors import ConfigError

__all__ = [
    "FAST_FILTER",
    "SLOW_FILTER",
    "ConverterParams",
    "EsrZero",
    "dc_gain_a",
    "discrete_converter_ss",
    "resonance_hz",
]

EsrZero = Literal["denominator", "numerator"]


@dataclass(frozen=True)
class ConverterParams:
    """Parameters of Eq. (8.15), SI units.

    Attributes
    ----------
    gain_a : A per unit duty, K = I_Battery/DutyCycle
    l_h : H, filter inductance L
    c_f : F, filter capacitance C
    r_load_ohm : ohm, load R on the bus
    r_l_ohm : ohm, inductor ESR r_L
    r_c_ohm : ohm, capacitor ESR r_C
    duty_zero : per unit, duty d0 giving zero current (steady state i = K (d - d0) / (1 + r_L/R))
    esr_zero : "denominator" (Eq. (8.15) as printed) or "numerator" (textbook ESR zero)
    """

    gain_a: float
    l_h: float
    c_f: float
    r_load_ohm: float = 2.4
    r_l_ohm: float = 0.010
    r_c_ohm: float = 0.005
    duty_zero: float = 0.5
    esr_zero: EsrZero = "denominator"

    def __post_init__(self) -> None:
        # gain_a is the scenario key converter.gain_a; the other fields are fixed per filter.
        def key(name: str) -> str:
            return "converter.gain_a" if name == "gain_a" else f"ConverterParams.{name}"

        for name in ("gain_a", "l_h", "c_f", "r_load_ohm"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{key(name)}: must be > 0, got {getattr(self, name)}")
        for name in ("r_l_ohm", "r_c_ohm"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"{key(name)}: must be >= 0, got {getattr(self, name)}")
        if not 0.0 <= self.duty_zero <= 1.0:
            raise ConfigError(f"ConverterParams.duty_zero: must be in [0, 1], got {self.duty_zero}")
        if self.esr_zero not in ("denominator", "numerator"):
            raise ConfigError(
                "ConverterParams.esr_zero: must be 'denominator' or 'numerator', got "
                f"{self.esr_zero!r}"
            )


#: Our choice, L = 10 uH, C = 10 uF (resonance 15.9 kHz): meets the thesis' 5-sample claim
#: with K = 25.
FAST_FILTER = ConverterParams(gain_a=25.0, l_h=10e-6, c_f=10e-6)
#: Our choice, L = 1 mH, C = 1 mF (resonance 159 Hz): with the thesis PI unstable above
#: K ~ 10.8 A/unit.
SLOW_FILTER = ConverterParams(gain_a=25.0, l_h=1e-3, c_f=1e-3)


def _filter_coefficients(params: ConverterParams) -> tuple[float, float, float]:
    """(a2, a1, a0) of the second-order factor a2 s^2 + a1 s + a0 of Eq. (8.15)."""
    p = params
    a2 = p.l_h * p.c_f
    a1 = p.l_h / p.r_load_ohm + (p.r_l_ohm + p.r_c_ohm) * p.c_f
    a0 = 1.0 + p.r_l_ohm / p.r_load_ohm
    return a2, a1, a0


def resonance_hz(params: ConverterParams) -> float:
    """Hz, LC resonance 1/(2 pi sqrt(L C)) of the output filter."""
    return 1.0 / (2.0 * math.pi * math.sqrt(params.l_h * params.c_f))


def dc_gain_a(params: ConverterParams) -> float:
    """A per unit duty, steady-state gain G(0) = K / (1 + r_L/R) of Eq. (8.15)."""
    return params.gain_a / (1.0 + params.r_l_ohm / params.r_load_ohm)


def _continuous_ss(params: ConverterParams) -> tuple[np.ndarray, ...]:
    """Well-scaled minimal continuous realisation (A, B, C, D) of Eq. (8.15), input d - d0.

    States: x1 (per unit) solves a2 x1'' + a1 x1' + a0 x1 = u; x2 = x1' / wn with
    wn = sqrt(a0/a2), so both are O(1); for the printed ESR pole x3 (A) is the output filtered by
    1/(1 + r_C C s). A companion form of the TF would have entries ~1e17 for the fast filter.
    """
    a2, a1, a0 = _filter_coefficients(params)
    wn = math.sqrt(a0 / a2)
    k = params.gain_a
    tau = params.r_c_ohm * params.c_f
    a_2 = np.array([[0.0, wn], [-a0 / (a2 * wn), -a1 / a2]])
    b_2 = np.array([[0.0], [1.0 / (a2 * wn)]])
    if params.esr_zero == "numerator":
        c = np.array([[k, k * tau * wn]])
        return a_2, b_2, c, np.zeros((1, 1))
    if tau == 0.0:
        return a_2, b_2, np.array([[k, 0.0]]), np.zeros((1, 1))
    a = np.zeros((3, 3))
    a[:2, :2] = a_2
    a[2, 0] = k / tau
    a[2, 2] = -1.0 / tau
    b = np.vstack([b_2, [[0.0]]])
    c = np.array([[0.0, 0.0, 1.0]])
    return a, b, c, np.zeros((1, 1))


def discrete_converter_ss(
    params: ConverterParams, ts: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """ZOH discretisation of Eq. (8.15): x[k+1] = A x[k] + B u[k], i[k] = C x[k] + D u[k].

    Parameters
    ----------
    params : converter parameters
    ts : s, sampling time (duty held constant over each sample)

    Returns
    -------
    (A (n, n), B (n, 1), C (1, n), D (1, 1)) float64 C-contiguous arrays; u = d - d0 per unit,
    i in A, n = 3 (ESR pole as printed) or 2 (ESR zero). D is always 0 (strictly proper plant).
    The realisation is minimal and scaled (see `_continuous_ss`); the ZOH is exact
    (matrix exponential of the augmented [[A, B], [0, 0]] Ts).
    """
    if not ts > 0:
        raise ConfigError(f"simulation.dt_s: the converter's sampling time must be > 0, got {ts}")
    a, b, c, d = _continuous_ss(params)
    n = a.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = a
    aug[:n, n:] = b
    phi = scipy.linalg.expm(aug * ts)
    out = (phi[:n, :n], phi[:n, n:], c, d)
    return tuple(np.ascontiguousarray(m, dtype=np.float64) for m in out)  # type: ignore[return-value]
