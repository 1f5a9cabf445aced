"""Common DC bus: capacitor dynamics and DC-bus signalling (thesis Sec. 8.1.3).

C_bus dV/dt = sum(I_RES) + sum(I_batt) - I_load. Eq. (8.13) prints the integrand as
I_demand - sum I_RES, which has the sign reversed: a generation deficit discharges the bus
capacitor and lowers the voltage, as the text around it says.
"""

from __future__ import annotations

from numba import njit

__all__ = ["bus_voltage_step", "demand_from_bus"]


@njit(cache=True)
def bus_voltage_step(v: float, i_net: float, dt: float, c_bus: float) -> float:
    """Exact bus voltage after dt s with a constant net injected current i_net A (Eq. (8.14))."""
    return v + dt * i_net / c_bus


@njit(cache=True)
def demand_from_bus(
    i_sources: float, v_before: float, v_after: float, dt: float, c_bus: float
) -> float:
    """DC-bus signalling: the load current implied by a voltage change (Eq. (8.14) inverted).

    Over an interval dt in which the measured source currents (RES + batteries) summed to
    i_sources, the bus moved from v_before to v_after, so the load drew
    I_load = i_sources - C_bus (v_after - v_before) / dt. The controller uses this instead of a
    load measurement.
    """
    return i_sources - c_bus * (v_after - v_before) / dt
