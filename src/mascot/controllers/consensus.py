"""SoC consensus of backup batteries and the dispatch of an islanded DC microgrid (thesis ch. 8).

Every function here is compiled with numba: the same code runs in the 1 s day loop and in the
1 ms converter-level loop. Currents are in A, positive when a battery discharges (feeds the
bus); SoC in [0, 1]; capacities in Ah.

Choices where Eq. (8.12) is silent (docs/thesis-notes.md):

- (8.12) divides by the sum of I_SoC over *all* batteries; we divide over the participating
  ones (I_error * Delta_i < 0), so the battery currents add up to I_error.
- Note that with this normalisation g and Delta T cancel out of the currents: they matter only
  through the condition 0 < g <= 1/D_max (8.4), which is still checked.
- SoCs equal within `equal_tol` (among the batteries that can act) share by capacity, (8.8).
- A battery at SoC 0 (1) cannot discharge (charge), Remark 3, and no battery is asked for more
  than brings it to 0 or 1 within the step. What the participants cannot take goes to the
  other batteries that can act, by capacity: same sign, so still no battery charges another.
  What no battery can take is returned: the caller sheds load (deficit) or curtails the
  sources (surplus).
- If no battery qualifies under (8.12) but some can act (e.g. only the lowest battery is not
  empty), they share by capacity.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from mascot.models.battery import current_headroom

__all__ = [
    "MODE_BALANCED",
    "MODE_CHARGE",
    "MODE_CURTAIL",
    "MODE_DEFICIT",
    "DispatchParams",
    "battery_currents",
    "consensus_terms",
    "dispatch",
    "source_currents",
]

MODE_BALANCED, MODE_DEFICIT, MODE_CHARGE, MODE_CURTAIL = 1, 2, 3, 4  # Sec. 8.1.2, Modes 1-4


class DispatchParams(NamedTuple):
    """What the microgrid controller knows besides its readings (fixed for a run).

    A named tuple of arrays and scalars, so the compiled functions take it as one argument.
    Build it with float64 arrays and Python floats: numba compiles once per field type.

    Attributes
    ----------
    capacity_ah : (N,) Ah, battery capacities C_i
    adjacency : (N, N) adjacency a_ij of the batteries' communication graph
    g : consensus gain of Eq. (8.10), 0 < g <= 1/D_max (8.4)
    rating : (M,) A, rated currents of the RES units (load sharing, Eq. 8.9)
    dt : s, the decision period Delta T (a battery is never asked for more than empties or
        fills it within dt)
    equal_tol : SoCs that differ by no more than this share by capacity, Eq. (8.8)
    mode_tol : A, |I_error| <= mode_tol is Mode 1 (batteries idle)
    i_limit : (N,) A, bound on each battery's current magnitude (inf if none)
    """

    capacity_ah: np.ndarray
    adjacency: np.ndarray
    g: float
    rating: np.ndarray
    dt: float
    equal_tol: float
    mode_tol: float
    i_limit: np.ndarray


@njit(cache=True)
def consensus_terms(soc: np.ndarray, adjacency: np.ndarray, g: float) -> np.ndarray:
    """Delta_i = g sum_j a_ij (SoC_j - SoC_i), the consensus input of Eq. (8.10); (N,)."""
    n = soc.shape[0]
    delta = np.zeros(n)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += adjacency[i, j] * (soc[j] - soc[i])
        delta[i] = g * acc
    return delta


@njit(cache=True)
def _water_fill(amount: float, weights: np.ndarray, limit: np.ndarray, out: np.ndarray) -> float:
    """Share `amount` >= 0 in proportion to `weights` without exceeding `limit - out`.

    Adds to `out` in place; returns what could not be placed.
    """
    active = weights > 0.0
    for _ in range(weights.shape[0] + 1):
        wsum = 0.0
        for i in range(weights.shape[0]):
            if active[i]:
                wsum += weights[i]
        if amount <= 0.0 or wsum <= 0.0:
            break
        clipped = False
        for i in range(weights.shape[0]):
            if active[i] and out[i] + amount * weights[i] / wsum >= limit[i]:
                clipped = True
        if not clipped:
            for i in range(weights.shape[0]):
                if active[i]:
                    out[i] += amount * weights[i] / wsum
            return 0.0
        for i in range(weights.shape[0]):
            if active[i] and out[i] + amount * weights[i] / wsum >= limit[i]:
                amount -= limit[i] - out[i]
                out[i] = limit[i]
                active[i] = False
    return max(amount, 0.0)


@njit(cache=True)
def battery_currents(soc: np.ndarray, i_error: float, params: DispatchParams) -> tuple:
    """Reference currents (N,) A for a mismatch `i_error` A, Eqs. (8.8), (8.11), (8.12).

    `params.i_limit` (N,) A bounds each battery's current magnitude (its converter's range;
    inf if none). Returns (currents, remainder): currents all have the sign of i_error (none
    charges another); remainder is the part of i_error no battery can take this step.
    """
    capacity_ah, dt, i_limit = params.capacity_ah, params.dt, params.i_limit
    n = soc.shape[0]
    out = np.zeros(n)
    if i_error == 0.0:
        return out, 0.0
    discharge, charge = current_headroom(soc, dt, capacity_ah)
    limit = np.minimum(discharge if i_error > 0.0 else charge, i_limit)
    lo, hi, any_eligible = 1.0, 0.0, False
    for i in range(n):
        if limit[i] > 0.0:
            any_eligible = True
            lo, hi = min(lo, soc[i]), max(hi, soc[i])
    if not any_eligible:
        return out, i_error
    weights = np.zeros(n)
    by_capacity = np.zeros(n)
    for i in range(n):
        if limit[i] > 0.0:
            by_capacity[i] = capacity_ah[i]
    if hi - lo > params.equal_tol:
        delta = consensus_terms(soc, params.adjacency, params.g)
        for i in range(n):
            if limit[i] > 0.0 and i_error * delta[i] < 0.0:
                weights[i] = capacity_ah[i] * 3600.0 / dt * abs(delta[i])  # |I_SoC_i|, (8.11)
    if weights.sum() == 0.0:
        weights = by_capacity.copy()  # (8.8), or nobody qualifies under (8.12)
    rest = _water_fill(abs(i_error), weights, limit, out)
    if rest > 0.0:  # participants saturated: the others that can act, by capacity
        for i in range(n):
            if out[i] >= limit[i]:
                by_capacity[i] = 0.0
        rest = _water_fill(rest, by_capacity, limit, out)
    sign = 1.0 if i_error > 0.0 else -1.0
    return sign * out, sign * rest


@njit(cache=True)
def source_currents(target: float, available: np.ndarray, rating: np.ndarray) -> np.ndarray:
    """RES currents supplying `target` A: MPPT (all available) if that is not more than the
    target, else load sharing in proportion to the ratings, Eq. (8.9), capped at what each
    source has available (what a capped source cannot give goes to the others)."""
    if target >= available.sum():
        return available.copy()
    out = np.zeros(available.shape[0])
    _water_fill(max(target, 0.0), rating.copy(), available, out)
    return out


@njit(cache=True)
def dispatch(
    soc: np.ndarray, i_load: float, available: np.ndarray, params: DispatchParams
) -> tuple:
    """One decision of the microgrid controller for an (estimated) load current i_load A.

    Returns (battery currents (N,), source currents (M,), shed A, mode, I_error A) with
    I_error = i_load - sum(available), the mismatch of Sec. 8.1.2 under MPPT.
    Mode 1: |I_error| <= mode_tol, batteries idle; Mode 2: deficit, batteries discharge (load
    shed if they cannot); Mode 3: surplus, batteries charge; Mode 4: surplus with every battery
    full, sources leave MPPT and share the load (8.9).
    """
    i_error = i_load - available.sum()
    n = soc.shape[0]
    if abs(i_error) <= params.mode_tol:
        return np.zeros(n), available.copy(), 0.0, MODE_BALANCED, i_error
    i_batt, rest = battery_currents(soc, i_error, params)
    if i_error > 0.0:
        return i_batt, available.copy(), rest, MODE_DEFICIT, i_error
    mode = MODE_CURTAIL if soc.min() >= 1.0 else MODE_CHARGE
    return (
        i_batt,
        source_currents(i_load - i_batt.sum(), available, params.rating),
        0.0,
        mode,
        i_error,
    )
