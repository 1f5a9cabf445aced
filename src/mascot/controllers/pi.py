"""Discrete PI current law of the battery converters, thesis ch. 8, §8.1.4 and Example 3.

The PI sets the duty cycle d from the error e = i_ref - i between the reference and the measured
battery current. Thesis gains: k_P = 0.001, k_I = 40 (per unit duty per A and per A s),
Ts = 1 ms; the thesis claims the reference is tracked within 5 samples (checked, with the
converter, by `mascot.controllers.current_loop`).

Discretisation: backward Euler, used both in `pi_tf` and in the time-domain `pi_step`:

    I[k] = I[k-1] + k_I Ts e[k],    d[k] = k_P e[k] + I[k]
    C(z) = k_P + k_I Ts z / (z - 1) = ((k_P + k_I Ts) z - k_P) / (z - 1)

so the current error acts on the duty in the same sample (the plant's ZOH supplies the one
sample of delay). Forward Euler (k_I Ts / (z - 1)) would add a second sample of delay and with
these gains leaves a pair of closed-loop poles at |z| ~ 0.99.

Saturation and anti-windup: d is clipped to [u_min, u_max] = [0, 1]; the integrator follows the
error only as far as the unsaturated output stays within the limits (conditional integration,
see `pi_step_scalar`), so it does not wind up during long saturations.

All functions are pure; parameters may be passed by keyword or position.
"""

from __future__ import annotations

from dataclasses import dataclass

import control

from mascot.errors import ConfigError

__all__ = ["THESIS_PI_GAINS", "PIGains", "pi_step", "pi_step_scalar", "pi_tf"]


@dataclass(frozen=True)
class PIGains:
    """Discrete PI gains and duty limits.

    Attributes
    ----------
    kp : per unit duty per A, proportional gain k_P
    ki : per unit duty per (A s), integral gain k_I
    ts : s, sampling time
    u_min, u_max : per unit, duty limits
    """

    kp: float = 0.001
    ki: float = 40.0
    ts: float = 1e-3
    u_min: float = 0.0
    u_max: float = 1.0

    def __post_init__(self) -> None:
        if not (self.kp >= 0 and self.ki >= 0):
            raise ConfigError(
                f"converter.kp, converter.ki: k_P and k_I must be >= 0, got k_P={self.kp}, "
                f"k_I={self.ki}"
            )
        if not self.ts > 0:
            raise ConfigError(f"simulation.dt_s: the PI sampling time must be > 0, got {self.ts}")
        if not self.u_min < self.u_max:
            raise ConfigError(f"PIGains.u_min: must be < u_max, got {self.u_min} and {self.u_max}")


#: The thesis' gains, Example 3: k_P = 0.001, k_I = 40, Ts = 1 ms, d in [0, 1].
THESIS_PI_GAINS = PIGains()


def pi_tf(gains: PIGains) -> control.TransferFunction:
    """Backward-Euler discrete PI C(z) = ((k_P + k_I Ts) z - k_P) / (z - 1), dt = Ts."""
    a = gains.ki * gains.ts
    return control.tf([gains.kp + a, -gains.kp], [1.0, -1.0], gains.ts)


def pi_step_scalar(
    integral: float,
    error: float,
    kp: float,
    ki: float,
    ts: float,
    u_min: float,
    u_max: float,
) -> tuple[float, float]:
    """One backward-Euler PI step on plain floats; `numba.njit(pi_step_scalar)` compiles it.

    Parameters
    ----------
    integral : per unit, integrator state I[k-1]
    error : A, e[k] = i_ref[k] - i[k]
    kp, ki, ts, u_min, u_max : as in `PIGains`

    Returns
    -------
    (u, new_integral): the saturated duty d[k] in [u_min, u_max] and I[k].

    Anti-windup by conditional integration: the integrator moves in the direction of the error
    only as far as the unsaturated output k_P e + I stays within [u_min, u_max]; if the output is
    already beyond that limit the integrator is frozen (I[k] = I[k-1]). Errors pulling the
    output back always integrate in full. Without saturation this is exactly
    I[k] = I[k-1] + k_I Ts e[k].
    """
    candidate = integral + ki * ts * error
    if error > 0.0 and kp * error + candidate > u_max:
        candidate = max(integral, u_max - kp * error)
    elif error < 0.0 and kp * error + candidate < u_min:
        candidate = min(integral, u_min - kp * error)
    u = kp * error + candidate
    if u > u_max:
        u = u_max
    elif u < u_min:
        u = u_min
    return u, candidate


def pi_step(state: float, error: float, gains: PIGains) -> tuple[float, float]:
    """One PI step: (duty d[k], new integrator state) from state I[k-1] and error e[k] (A).

    Pure wrapper around `pi_step_scalar` (same arithmetic, see there).
    """
    return pi_step_scalar(
        float(state), float(error), gains.kp, gains.ki, gains.ts, gains.u_min, gains.u_max
    )
