"""Bounded-velocity nonlinear controller of the grid formation, thesis Sec. 7.3, Eq. (7.27).

For each axis c of a double integrator (7.1), c' = v, v' = u, the law

    u = -K_d (2M/pi) sin(a v) cos(a v) - (2M/pi) K_p cos^2(a v) (v / tan(a v)) (c - c_r),
    a = pi / (2M),

drives c to c_r with |v| < M for all t (the theorem of Sec. 7.3, proved with the change of
coordinates xi_2 = tan(a v) (7.28) and the Lyapunov function (7.32)).

Numerics: v / tan(a v) has the finite limit 1/a = 2M/pi at v = 0; it is evaluated as
cos(a v) v / sin(a v), and as 1/a at exactly 0. At |v| -> M both terms vanish (cos -> 0),
which is what keeps v inside the bound in continuous time; a discrete integrator can still
step onto or past M, so velocities are first clipped to (1 - 1e-12) M, where the law is
defined and pushes back inward. The law is one numba ufunc: each agent applies it to its own
three axes every control step, where NumPy's per-call overhead on 3-vectors cost four times
the arithmetic. It is called as the NumPy ufunc numba built (`.ufunc`): numba's dynamic
wrapper around it costs another 7 us per call, more than the law.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "bounded_velocity_control",
    "bounded_velocity_control_3",
    "bounded_velocity_law",
    "lyapunov",
    "pursuit_lag",
    "to_xi",
]

_INSIDE = 1.0 - 1e-12


def _law(c: float, v: float, c_ref: float, kp: float, kd: float, m: float) -> float:
    a = math.pi / (2.0 * m)
    v = min(max(v, -_INSIDE * m), _INSIDE * m)
    av = a * v
    cos, sin = math.cos(av), math.sin(av)
    v_over_tan = cos / a if av == 0.0 else cos * v / sin  # v / tan(a v), = 2M/pi at v = 0
    gain = 2.0 * m / math.pi
    return -kd * gain * sin * cos - gain * kp * cos * cos * v_over_tan * (c - c_ref)


# One law, compiled twice: as a ufunc for arrays of any shape, and for one agent's three axes
# (numba's dispatch of one call on three 3-vectors costs a third of the ufunc's).
_LAW = numba.vectorize(
    ["float64(float64, float64, float64, float64, float64, float64)"], cache=True
)(_law).ufunc  # every signature is compiled: the plain NumPy ufunc
# (7.27) on one axis (c, v, c_ref, kp, kd, m), compiled: for compiled agent internals.
bounded_velocity_law = numba.njit(cache=True)(_law)


@numba.njit(cache=True)
def bounded_velocity_control_3(position, velocity, reference, kp, kd, m):  # pragma: no cover
    """`bounded_velocity_control` of one agent, compiled: position, velocity, reference (3,)
    float64 arrays, kp, kd, m floats; the same bits (the same law)."""
    u = np.empty(3)
    for i in range(3):
        u[i] = bounded_velocity_law(position[i], velocity[i], reference[i], kp, kd, m)
    return u


def bounded_velocity_control(
    position: np.ndarray,
    velocity: np.ndarray,
    reference: np.ndarray,
    *,
    kp: float,
    kd: float,
    m: float,
) -> np.ndarray:
    """Acceleration command u of Eq. (7.27), elementwise on arrays of any common shape.

    position, reference m; velocity m/s (|v| < m); kp 1/s^2 > 0; kd 1/s > 0; m m/s > 0.
    """
    return _LAW(position, velocity, reference, kp, kd, m)


def to_xi(position: np.ndarray, velocity: np.ndarray, *, m: float) -> tuple[np.ndarray, np.ndarray]:
    """The change of coordinates (7.28): xi_1 = c, xi_2 = tan(pi v / (2M))."""
    return np.asarray(position, dtype=float), np.tan(
        np.pi * np.asarray(velocity, dtype=float) / (2 * m)
    )


def lyapunov(position, velocity, reference, *, kp: float, m: float) -> np.ndarray:
    """V = xi_2^2 / 2 + K_p (xi_1 - xi_1^r)^2 / 2, Eq. (7.32); non-increasing along (7.27)."""
    xi1, xi2 = to_xi(position, velocity, m=m)
    return 0.5 * xi2**2 + 0.5 * kp * (xi1 - np.asarray(reference, dtype=float)) ** 2


def pursuit_lag(speed_mps: float, *, kp: float, kd: float, m: float) -> float:
    """Steady distance, m, by which (7.27) trails a reference moving at constant `speed_mps`.

    Setting u = 0 at v = speed in (7.27) gives e = (K_d / K_p) tan^2(pi v / 2M) / v. A follower
    trails its neighbour by this much on top of the gamma it was asked for, so the agents behind
    the leader detach once it exceeds gamma (see docs/thesis-notes.md).
    """
    if speed_mps <= 0:
        return 0.0
    return kd / kp * np.tan(np.pi * speed_mps / (2 * m)) ** 2 / speed_mps
