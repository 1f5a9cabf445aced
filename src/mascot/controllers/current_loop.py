"""Design and analysis of the battery converters' current loop, thesis ch. 8, §8.1.4 and
Example 3: the converter (8.15) under the discrete PI of `mascot.controllers.pi`.

Closed-loop poles, margins, step response and settling (`loop_analysis`), the largest stable
plant gain (`max_stable_gain_a`), the stability check a scenario must pass
(`check_pi_stability`), and a duty-saturated time-domain simulation of the loop
(`simulate_current_loop`).

Finding (see `mascot.models.converter`; the thesis gives no filter values, both filters are
our choices): the thesis' claim that the PI tracks the reference within 5 samples holds for a
filter whose resonance is far above the 500 Hz Nyquist frequency (`FAST_FILTER`,
10 uH / 10 uF, 15.9 kHz, K = 25 A/unit: 3 samples to 2 %, gain margin 1.9, phase margin
61 deg). With a 1 mH / 1 mF filter (`SLOW_FILTER`, 159 Hz) the loop is unstable above
K ~ 10.8 A/unit at full load, and never settles within 5 samples at any gain.
`check_pi_stability` turns the unstable case into a `ConfigError`.

All functions are pure; parameters may be passed by keyword or position.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import control
import numpy as np

from mascot.controllers.pi import PIGains, pi_step_scalar, pi_tf
from mascot.errors import ConfigError
from mascot.models.converter import (
    ConverterParams,
    discrete_converter_ss,
    resonance_hz,
)

__all__ = [
    "LoopReport",
    "check_pi_stability",
    "closed_loop_ss",
    "loop_analysis",
    "max_stable_gain_a",
    "simulate_current_loop",
]

_SETTLE_BAND = 0.02
_STEP_SAMPLES = 30
_MAX_SETTLE_HORIZON = 50_000


def _closed_loop(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, gains: PIGains
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    g = gains.kp + gains.ki * gains.ts
    n = a.shape[0]
    a_cl = np.zeros((n + 1, n + 1))
    a_cl[:n, :n] = a - g * (b @ c)
    a_cl[:n, n:] = b
    a_cl[n:, :n] = -gains.ki * gains.ts * c
    a_cl[n, n] = 1.0
    b_cl = np.vstack([g * b, [[gains.ki * gains.ts]]])
    c_cl = np.hstack([c, [[0.0]]])
    return a_cl, b_cl, c_cl


def closed_loop_ss(
    converter_params: ConverterParams, gains: PIGains, *, gain_a: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear (unsaturated) closed loop reference -> current, (A_cl, B_cl, C_cl).

    State [x[k]; I[k-1] - d0] with x the plant state of `discrete_converter_ss`; output i[k]
    (A per A of reference). `gain_a` (A/unit duty) replaces the plant gain K (the discretised
    plant is linear in K).
    """
    a, b, c, d = discrete_converter_ss(converter_params, gains.ts)
    if np.any(d != 0.0):
        raise ValueError("the converter model must be strictly proper")
    if gain_a is not None:
        b = b * (gain_a / converter_params.gain_a)
    return _closed_loop(a, b, c, gains)


def max_stable_gain_a(
    converter_params: ConverterParams, gains: PIGains, *, k_min: float = 1e-3, k_max: float = 1e4
) -> float:
    """A per unit duty, largest plant gain K with all closed-loop poles inside the unit circle.

    Scans K on a log grid over [k_min, k_max] for the first unstable value, then bisects
    (relative precision ~1e-10). Returns inf if the loop is stable over the whole grid and 0 if
    it is already unstable at k_min.
    """
    a, b1, c, _ = discrete_converter_ss(converter_params, gains.ts)
    b1 = b1 / converter_params.gain_a

    def unstable(k: float) -> bool:
        a_cl, _, _ = _closed_loop(a, b1 * k, c, gains)
        return bool(np.max(np.abs(np.linalg.eigvals(a_cl))) >= 1.0)

    grid = np.geomspace(k_min, k_max, 241)
    if unstable(grid[0]):
        return 0.0
    lo = grid[0]
    for k in grid[1:]:
        if unstable(k):
            hi = k
            break
        lo = k
    else:
        return math.inf
    while hi / lo - 1.0 > 1e-10:
        mid = math.sqrt(lo * hi)
        if unstable(mid):
            hi = mid
        else:
            lo = mid
    return float(lo)


@dataclass(frozen=True, eq=False)
class LoopReport:
    """Linear analysis of the discrete current loop (see `loop_analysis`).

    Attributes
    ----------
    converter, gains : the analysed design
    poles : complex (n,), closed-loop discrete poles
    spectral_radius : max |pole|
    stable : all poles strictly inside the unit circle
    gain_margin : factor by which K can be multiplied before instability (< 1: unstable);
        equals max_stable_gain_a / K
    gain_margin_db : 20 log10(gain_margin)
    phase_crossover_hz : Hz, frequency of the pole on the unit circle at K = max_stable_gain_a
    phase_margin_deg : deg, of the open loop C(z) G_d(z) (control.stability_margins)
    crossover_hz : Hz, gain-crossover frequency |C G_d| = 1
    step_response : (30,) A per A, closed-loop unit-step response i[k], k = 0..29, linear
    final_value : A per A, closed-loop DC gain (1 with integral action when stable, else nan)
    settling_samples : first k after which |i - final| <= 2 % of final stays true (from a long
        enough response), None if unstable or not settled within 50 000 samples
    resonance_hz : Hz, LC resonance 1/(2 pi sqrt(L C))
    max_stable_gain_a : A per unit duty, see `max_stable_gain_a`
    open_loop : discrete open loop C(z) G_d(z) (dt = Ts, after control.minreal), for Bode plots
    """

    converter: ConverterParams
    gains: PIGains
    poles: np.ndarray
    spectral_radius: float
    stable: bool
    gain_margin: float
    gain_margin_db: float
    phase_crossover_hz: float
    phase_margin_deg: float
    crossover_hz: float
    step_response: np.ndarray
    final_value: float
    settling_samples: int | None
    resonance_hz: float
    max_stable_gain_a: float
    open_loop: control.TransferFunction


def _settling(a_cl, b_cl, c_cl, final: float, radius: float) -> int | None:
    if radius <= 1e-12:
        horizon = _STEP_SAMPLES + a_cl.shape[0]
    else:
        horizon = _STEP_SAMPLES + math.ceil(math.log(1e-6) / math.log(radius))
    if horizon > _MAX_SETTLE_HORIZON:
        return None
    y = _step(a_cl, b_cl, c_cl, horizon)
    bad = np.flatnonzero(np.abs(y - final) > _SETTLE_BAND * abs(final))
    return 0 if bad.size == 0 else int(bad[-1]) + 1


def _step(a_cl: np.ndarray, b_cl: np.ndarray, c_cl: np.ndarray, n: int) -> np.ndarray:
    z = np.zeros(a_cl.shape[0])
    b = b_cl[:, 0]
    c = c_cl[0]
    y = np.empty(n)
    for k in range(n):
        y[k] = c @ z
        z = a_cl @ z + b
    return y


def _phase_crossover_hz(converter_params: ConverterParams, gains: PIGains, k_crit: float) -> float:
    if not math.isfinite(k_crit) or k_crit <= 0.0:
        return math.nan
    a_cl, _, _ = closed_loop_ss(converter_params, gains, gain_a=k_crit)
    poles = np.linalg.eigvals(a_cl)
    edge = poles[np.argmax(np.abs(poles))]
    return abs(float(np.angle(edge))) / (2.0 * math.pi * gains.ts)


def loop_analysis(converter_params: ConverterParams, gains: PIGains) -> LoopReport:
    """Closed-loop poles, margins, step response and settling of the discrete current loop.

    The plant is the ZOH discretisation of Eq. (8.15) (`discrete_converter_ss`) and the
    controller the backward-Euler PI (`pi_tf`); saturation is ignored (linear analysis).
    """
    a_cl, b_cl, c_cl = closed_loop_ss(converter_params, gains)
    poles = np.linalg.eigvals(a_cl)
    radius = float(np.max(np.abs(poles)))
    stable = radius < 1.0
    step = _step(a_cl, b_cl, c_cl, _STEP_SAMPLES)
    if stable:
        eye = np.eye(a_cl.shape[0])
        final = float((c_cl @ np.linalg.solve(eye - a_cl, b_cl))[0, 0])
        settling = _settling(a_cl, b_cl, c_cl, final, radius)
    else:
        final, settling = math.nan, None

    k_crit = max_stable_gain_a(converter_params, gains)
    gm = k_crit / converter_params.gain_a
    plant = control.ss2tf(control.ss(*discrete_converter_ss(converter_params, gains.ts), gains.ts))
    # minreal drops the ~1e-88 coefficients left by the fast ESR/LC poles (z ~ 0), on which
    # the 'poly' method of stability_margins otherwise fails (returns pm = inf).
    open_loop = control.minreal(pi_tf(gains) * plant, verbose=False)
    with warnings.catch_warnings():
        # control warns about its method fallback and divides by zero evaluating at z = 1
        warnings.simplefilter("ignore", UserWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        _, pm, _, _, wgc, _ = control.stability_margins(open_loop)
    return LoopReport(
        converter=converter_params,
        gains=gains,
        poles=poles,
        spectral_radius=radius,
        stable=stable,
        gain_margin=gm,
        gain_margin_db=20.0 * math.log10(gm) if gm > 0 else -math.inf,
        phase_crossover_hz=_phase_crossover_hz(converter_params, gains, k_crit),
        phase_margin_deg=float(pm),
        crossover_hz=float(wgc) / (2.0 * math.pi),
        step_response=step,
        final_value=final,
        settling_samples=settling,
        resonance_hz=resonance_hz(converter_params),
        max_stable_gain_a=k_crit,
        open_loop=open_loop,
    )


def check_pi_stability(converter_params: ConverterParams, gains: PIGains) -> LoopReport:
    """`loop_analysis` of the design; raise `ConfigError` (one line) if the loop is unstable."""
    report = loop_analysis(converter_params, gains)
    if not report.stable:
        raise ConfigError(
            f"converter.ki: k_P={gains.kp:g} (converter.kp), k_I={gains.ki:g} make the current "
            f"loop unstable with this converter (plant gain converter.gain_a = "
            f"{converter_params.gain_a:g} A/unit duty, gain margin {report.gain_margin:.2f}, "
            f"max stable plant gain {report.max_stable_gain_a:.3g} A/unit duty); lower "
            f"converter.ki or converter.gain_a, or use converter.filter = 'fast'"
        )
    return report


def simulate_current_loop(
    converter_params: ConverterParams,
    gains: PIGains,
    reference: np.ndarray,
    *,
    return_duty: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Nonlinear (duty-saturated) simulation of the sampled current loop.

    Starts at rest: plant state 0 (i = 0) and integrator at d0 = `duty_zero`, so d[0] = d0 for
    zero error. At each sample k: i[k] = C x[k], d[k] = `pi_step`(i_ref[k] - i[k]) in
    [u_min, u_max], x[k+1] = A x[k] + B (d[k] - d0).

    Parameters
    ----------
    reference : (n,) A, current reference i_ref[k]
    return_duty : also return the duties

    Returns
    -------
    currents (n,) A, i[k] measured at sample k before d[k] is applied; with `return_duty`,
    (currents, duties (n,) per unit).
    """
    ref = np.asarray(reference, dtype=np.float64).ravel()
    a, b, c, _ = discrete_converter_ss(converter_params, gains.ts)
    b = b[:, 0]
    c = c[0]
    d0 = converter_params.duty_zero
    x = np.zeros(a.shape[0])
    integral = d0
    currents = np.empty(ref.size)
    duties = np.empty(ref.size)
    for k in range(ref.size):
        i = float(c @ x)
        u, integral = pi_step_scalar(
            integral, ref[k] - i, gains.kp, gains.ki, gains.ts, gains.u_min, gains.u_max
        )
        currents[k] = i
        duties[k] = u
        x = a @ x + b * (u - d0)
    if return_duty:
        return currents, duties
    return currents
