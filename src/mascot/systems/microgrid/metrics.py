"""Metrics of a microgrid run: pure functions of a `MicrogridResult` (its trace, its running
totals and the consensus tolerance it records).

Keys are stable snake_case with units in the name; `docs/scenarios.md` lists them.
"""

from __future__ import annotations

import numpy as np

from mascot.systems.microgrid.result import MicrogridResult

__all__ = ["consensus_time", "microgrid_metrics"]


def consensus_time(time: np.ndarray, soc: np.ndarray, tolerance: float) -> float | None:
    """First time after which the SoC spread (max - min) stays below `tolerance`; None if the
    spread is still above it at the end."""
    spread = soc.max(axis=1) - soc.min(axis=1)
    above = np.flatnonzero(spread >= tolerance)
    if len(above) == 0:
        return float(time[0])
    if above[-1] == len(time) - 1:
        return None
    return float(time[above[-1] + 1])


def _estimate_error(result: MicrogridResult) -> dict[str, float]:
    """p50, p95, max of |signalling estimate - true load| A over the steps."""
    p50, p95, top = (float(x) for x in np.asarray(result.totals_load_estimate_error_a))
    return {"p50": p50, "p95": p95, "max": top}


def microgrid_metrics(result: MicrogridResult) -> dict[str, object]:
    """metrics.json of a microgrid run. Energies are at the nominal bus voltage (Wh = A h V)."""
    v = result.v_nom_v
    tolerance = result.consensus_tolerance
    mode_time = np.asarray(result.totals_mode_time_s, dtype=float)
    return {
        "plant": result.plant,
        "n_batteries": int(result.soc.shape[1]),
        "duration_s": float(result.totals_duration_s),
        "soc_final": [float(x) for x in result.soc_final],
        "soc_spread_final": float(result.soc_final.max() - result.soc_final.min()),
        "consensus_tolerance": float(tolerance),
        "consensus_time_s": consensus_time(result.time, result.soc, tolerance),
        "circulating_current_events": int(result.totals_circulating_events),
        "circulating_current_events_reference": int(result.totals_circulating_events_reference),
        "unserved_energy_wh": float(result.totals_shed_ah) * v,
        "curtailed_energy_wh": float(result.totals_curtailed_ah) * v,
        "bus_voltage_max_dev_v": float(result.totals_max_dev_v),
        "bus_balance_max_residual_a": float(result.totals_max_residual_a),
        "time_in_mode_s": {f"mode_{k}": float(mode_time[k]) for k in range(1, 5)},
        "load_estimate_error_a": _estimate_error(result),
        "charge_balance_error_ah": float(
            np.max(
                np.abs(
                    np.asarray(result.totals_charge_ah)
                    - result.capacity_ah * (result.soc[0] - result.soc_final)
                )
            )
        ),
    }
