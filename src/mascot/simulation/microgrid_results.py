"""Result container of a microgrid run and its on-disk form (`trace.npz`).

Axis convention `(time, unit)`: samples every `dt_s` s (every recorded sample for the
converter plant). Currents in A, positive when a battery discharges or a source supplies.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

__all__ = ["MicrogridResult"]


@dataclass(frozen=True)
class MicrogridResult:
    """Trace of a microgrid run.

    time (T,) s; soc (T, N); v_bus (T,) V; i_batt (T, N) A (actual); i_ref (T, N) A (the
    controller's references; equal to i_batt for ideal converters); i_res (T, M) A supplied;
    available (T, M) A under MPPT; load (T,) A demanded; shed (T,) A not served; mode (T,)
    in {1, 2, 3, 4}; capacity_ah (N,); res_names; dt_s (sampling of the trace); plant.
    `totals` holds what the converter loop sums over every 1 ms sample (see metrics).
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
    res_names: tuple[str, ...] = ()
    totals: dict = field(default_factory=dict)

    def save(self, path: str | Path) -> None:
        data = {k: v for k, v in asdict(self).items() if k not in ("totals", "res_names")}
        data["res_names"] = np.array(self.res_names, dtype=str)
        for key, value in self.totals.items():
            data[f"totals_{key}"] = np.asarray(value)
        np.savez(Path(path), **data)

    @classmethod
    def read(cls, path: str | Path) -> MicrogridResult:
        with np.load(Path(path), allow_pickle=False) as data:
            values = {}
            for f in fields(cls):
                if f.name == "totals":
                    values["totals"] = {
                        k.removeprefix("totals_"): data[k]
                        for k in data.files
                        if k.startswith("totals_")
                    }
                elif f.name == "res_names":
                    values["res_names"] = tuple(str(x) for x in data["res_names"])
                elif f.name in ("dt_s", "v_nom_v"):
                    values[f.name] = float(data[f.name])
                elif f.name == "plant":
                    values[f.name] = str(data[f.name])
                else:
                    values[f.name] = data[f.name]
        return cls(**values)
