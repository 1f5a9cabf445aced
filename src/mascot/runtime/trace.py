"""The on-disk form of every result container: a frozen dataclass of arrays and scalars as
`trace.npz` (no pickles).

Axis convention: `(time, agent, dim)`. Sample `k` is time `k * ts_s`; arrays of states have
`T + 1` samples (initial state included), arrays of inputs and per-step solver data have `T`.
Agent 0 is the leader.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import MISSING, asdict, fields
from pathlib import Path
from typing import ClassVar

import numpy as np

__all__ = ["LegacyFields", "NpzTrace"]

_SCALARS = {"float": float, "bool": bool, "int": int, "str": str}
# field -> (the older field it replaced, the conversion of that field's array)
LegacyFields = dict[str, tuple[str, Callable[[np.ndarray], np.ndarray]]]


class NpzTrace:
    """Save/read a frozen dataclass of arrays and scalars as an uncompressed `.npz` (no pickles).

    A field missing from the file (a trace written before the field existed) is converted
    from the field it replaced (`LEGACY_FIELDS`) or takes its default; without either the
    read fails with the field's name.
    """

    LEGACY_FIELDS: ClassVar[LegacyFields] = {}

    def save(self, path: str | Path) -> None:
        np.savez(Path(path), **{k: np.asarray(v) for k, v in asdict(self).items()})

    @classmethod
    def read(cls, path: str | Path):
        with np.load(Path(path), allow_pickle=False) as data:
            values = {}
            for f in fields(cls):
                old, convert = cls.LEGACY_FIELDS.get(f.name, (None, None))
                if f.name in data.files:
                    cast = _SCALARS.get(f.type if isinstance(f.type, str) else f.type.__name__)
                    values[f.name] = cast(data[f.name]) if cast else data[f.name]
                elif old in data.files:
                    values[f.name] = convert(data[old])
                elif f.default is MISSING and f.default_factory is MISSING:
                    raise ValueError(f"{path}: the trace has no {f.name!r}")
        return cls(**values)
