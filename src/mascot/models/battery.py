"""Battery state of charge by Coulomb counting, Eq. (8.5).

Sign convention (thesis Sec. 8.1.2): a positive current discharges the battery (it feeds the
bus), a negative one charges it. SoC is a fraction in [0, 1]; capacity in Ah.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["current_headroom", "soc_step"]


@njit(cache=True)
def soc_step(
    soc: np.ndarray, current: np.ndarray, dt: float, capacity_ah: np.ndarray
) -> np.ndarray:
    """SoC(k+1) = SoC(k) - dT I(k) / (C 3600), Eq. (8.5), clipped to [0, 1].

    soc (N,), current (N,) A, dt s, capacity_ah (N,) Ah. The controllers never ask for more
    than `current_headroom`, so the clip only removes rounding.
    """
    out = soc - dt * current / (capacity_ah * 3600.0)
    return np.minimum(np.maximum(out, 0.0), 1.0)


@njit(cache=True)
def current_headroom(soc: np.ndarray, dt: float, capacity_ah: np.ndarray) -> tuple:
    """Largest discharge and charge currents (both >= 0, A) that keep SoC in [0, 1] over dt.

    A battery at SoC = 0 cannot discharge and one at SoC = 1 cannot charge (Remark 3).
    """
    scale = capacity_ah * 3600.0 / dt
    return soc * scale, (1.0 - soc) * scale
