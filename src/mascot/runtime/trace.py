"""The trace containers every result builds on, and their on-disk form (`trace.npz`).

Axis convention: `(time, agent, dim)`. Sample `k` is time `k * ts_s`; arrays of states have
`T + 1` samples (initial state included), arrays of inputs and per-step solver data have `T`.
Agent 0 is the leader.
"""

from __future__ import annotations

from dataclasses import MISSING, asdict, dataclass, fields
from pathlib import Path

import numpy as np

__all__ = ["NpzTrace", "SwarmTrace"]

_SCALARS = {"float": float, "bool": bool, "int": int, "str": str}


class NpzTrace:
    """Save/read a frozen dataclass of arrays and scalars as an uncompressed `.npz` (no pickles).

    A field missing from the file (a trace written before the field existed) takes its
    default; without one the read fails with the field's name.
    """

    def save(self, path: str | Path) -> None:
        np.savez(Path(path), **{k: np.asarray(v) for k, v in asdict(self).items()})

    @classmethod
    def read(cls, path: str | Path):
        with np.load(Path(path), allow_pickle=False) as data:
            values = {}
            for f in fields(cls):
                if f.name not in data.files:
                    if f.default is MISSING and f.default_factory is MISSING:
                        raise ValueError(f"{path}: the trace has no {f.name!r}")
                    continue
                cast = _SCALARS.get(f.type if isinstance(f.type, str) else f.type.__name__)
                values[f.name] = cast(data[f.name]) if cast else data[f.name]
        return cls(**values)


@dataclass(frozen=True)
class SwarmTrace(NpzTrace):
    """What every swarm result has, SI units, axis convention `(time, agent, dim)`.

    Attributes
    ----------
    time : (T+1,) s
    positions : (T+1, N, 3) m, columns x, y, z
    inputs : (T, N, 3) the commands applied over [t_k, t_k+1) (velocities m/s for (4.1),
        accelerations m/s^2 for (7.1))
    bandwidth : (T+1, N) kbit/s measured by each agent at its position
    path_ref : (T+1, 2) m, the leader's reference point on the path
    path_xy : (M, 2) m, the predefined path sampled densely (for plots)
    area_bounds : (4,) m, (xmin, ymin, xmax, ymax) of the target area
    bandwidth_grid : (ny, nx) kbit/s, bandwidth at the grid nodes (for plots)
    messages_sent, bytes_sent : (N,) int, what each agent sent over the run
    exchange_rounds : (T,) int, exchange rounds the executor ran in each step
    ts_s : control period, s
    aperture_deg : camera aperture phi, deg
    r_safe_m : safety radius R_safe, m (agents must stay 2 R_safe apart)
    mission_complete : the leader reached the end of the path before the time limit
    """

    time: np.ndarray
    positions: np.ndarray
    inputs: np.ndarray
    bandwidth: np.ndarray
    path_ref: np.ndarray
    path_xy: np.ndarray
    area_bounds: np.ndarray
    bandwidth_grid: np.ndarray
    messages_sent: np.ndarray
    bytes_sent: np.ndarray
    exchange_rounds: np.ndarray
    ts_s: float
    aperture_deg: float
    r_safe_m: float
    mission_complete: bool

    @property
    def n_agents(self) -> int:
        return self.positions.shape[1]

    @property
    def half_sides(self) -> np.ndarray:
        """(T+1, N) m, half side of each square footprint, Eqs. (4.8)/(7.2): z tan(phi/2)."""
        return self.positions[:, :, 2] * np.tan(np.deg2rad(self.aperture_deg) / 2.0)
