"""Result container of a microgrid run and its on-disk form (`trace.npz`).

Axis convention `(time, unit)`: samples every `dt_s` s (every recorded sample for the
converter plant). Currents in A, positive when a battery discharges or a source supplies.

The result holds everything its metrics and plots read (`systems.microgrid.metrics`,
`systems.microgrid.plots`, `plots.converter`): the trace, the totals the loops keep over
every controller sample, the consensus tolerance and, for the converter plant, the current
loop that ran (converter and PI), so none of them needs the scenario.
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass, field, fields
from typing import TYPE_CHECKING

import numpy as np

from mascot.runtime.trace import NpzTrace

if TYPE_CHECKING:
    from mascot.controllers.pi import PIGains
    from mascot.models.converter import ConverterParams

__all__ = ["MicrogridResult", "from_record", "to_record"]


def to_record(params) -> np.ndarray:
    """A frozen dataclass of numbers and strings as a 0-d numpy record, which `trace.npz`
    keeps without pickles; `from_record` gives the dataclass back."""
    values = astuple(params)
    names = [f.name for f in fields(params)]
    dtype = [(n, np.asarray(v).dtype) for n, v in zip(names, values, strict=True)]
    return np.array(values, dtype=dtype)


def from_record(cls: type, record: np.ndarray):
    """The dataclass `cls` from a record written by `to_record`; None for an empty record."""
    if record.size == 0:
        return None
    return cls(**{name: record[name].item() for name in record.dtype.names})


def _no_record() -> np.ndarray:
    return np.empty(0)


@dataclass(frozen=True)
class MicrogridResult(NpzTrace):
    """Trace of a microgrid run.

    time (T,) s; soc (T, N); v_bus (T,) V; i_batt (T, N) A (actual); i_ref (T, N) A (the
    controller's references; equal to i_batt for ideal converters); i_res (T, M) A supplied;
    available (T, M) A under MPPT; load (T,) A demanded; shed (T,) A not served; mode (T,)
    in {1, 2, 3, 4}; capacity_ah (N,); soc_final (N,), the SoCs after the last step; dt_s
    (sampling of the trace); plant ("ideal" or "converter"); v_nom_v V.

    `totals_*`: what the loops sum over every controller sample (every 1 ms sample of the
    converter plant, which the trace keeps only every `record_every`): the simulated
    duration s, circulating-current samples (actual currents and references), max |bus
    residual| A, max |V_bus - V_nom| V, shed and curtailed charge Ah, charge (N,) Ah taken
    from each battery, time (5,) s in each mode (index = mode), and (p50, p95, max) A of
    |signalling estimate - load|.

    res_names: the RES units' names; consensus_tolerance: the SoC spread under which the
    batteries count as agreed (`consensus.consensus_tolerance`; NaN in traces written before
    the result recorded it); converter, pi_gains: the converter plant's `ConverterParams` and
    `PIGains` as records (`current_loop`; empty for ideal converters and older traces).
    """

    time: np.ndarray
    soc: np.ndarray
    v_bus: np.ndarray
    i_batt: np.ndarray
    i_ref: np.ndarray
    i_res: np.ndarray
    available: np.ndarray
    load: np.ndarray
    shed: np.ndarray
    mode: np.ndarray
    capacity_ah: np.ndarray
    soc_final: np.ndarray
    dt_s: float
    plant: str
    v_nom_v: float
    totals_duration_s: float
    totals_circulating_events: int
    totals_circulating_events_reference: int
    totals_max_residual_a: float
    totals_max_dev_v: float
    totals_shed_ah: float
    totals_curtailed_ah: float
    totals_charge_ah: np.ndarray
    totals_mode_time_s: np.ndarray
    totals_load_estimate_error_a: np.ndarray
    res_names: tuple[str, ...] = ()
    consensus_tolerance: float = math.nan
    converter: np.ndarray = field(default_factory=_no_record)
    pi_gains: np.ndarray = field(default_factory=_no_record)

    def __post_init__(self) -> None:
        # A trace gives the names back as an array of numpy strings: keep a tuple of str.
        names = tuple(str(n) for n in np.asarray(self.res_names).ravel())
        object.__setattr__(self, "res_names", names)

    def current_loop(self) -> tuple[ConverterParams, PIGains] | None:
        """The converter and PI gains the converter plant ran with; None if not recorded."""
        # imported here: reading a trace should not load python-control (pulled in by the PI)
        from mascot.controllers.pi import PIGains
        from mascot.models.converter import ConverterParams

        params = from_record(ConverterParams, self.converter)
        gains = from_record(PIGains, self.pi_gains)
        return None if params is None or gains is None else (params, gains)
