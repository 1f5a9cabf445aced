"""Microgrid profiles (ch. 8) as CSV: knots with columns ``time_s, demand_a, <res names>...``."""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from mascot.environment.profiles import DayProfiles, _positive
from mascot.errors import ConfigError
from mascot.scenarios.files import read_text_file

__all__ = ["MAX_CSV_BYTES", "load_profile_csv", "save_profile_csv"]

# The largest profile CSV read: a day at 1 s is about 4 MB; 64 MiB (some 1.5 M rows, 18 days at
# 1 s) keeps the parsed rows within a few GB.
MAX_CSV_BYTES = 64 * 2**20


def save_profile_csv(profiles: DayProfiles, path: str | os.PathLike[str]) -> Path:
    """Write the knots as CSV with columns ``time_s, demand_a, <res names>...``.

    Values are written with 17 significant digits, so `load_profile_csv` restores them exactly.

    Parameters
    ----------
    profiles : DayProfiles
        Profiles to write.
    path : str or os.PathLike
        Destination file (parent directory must exist).

    Returns
    -------
    pathlib.Path
        The written path.
    """
    p = Path(path)
    table = np.column_stack([profiles.knots_s, profiles.demand_knots_a, profiles.res_knots_a])
    with p.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(["time_s", "demand_a", *profiles.res_names])
        for row in table:
            writer.writerow([f"{v:.17g}" for v in row])
    return p


def load_profile_csv(
    path: str | os.PathLike[str],
    *,
    res_max_a: Mapping[str, float] | Sequence[float],
    dt_s: float = 1.0,
    duration_s: float | None = None,
) -> DayProfiles:
    """Read profile knots from a CSV file with columns ``time_s, demand_a, <res names>...``.

    Parameters
    ----------
    path : str or os.PathLike
        CSV file with a header row; times in s, currents in A. Rows are knots of a
        piecewise-linear profile.
    res_max_a : mapping of str to float, or sequence of float
        Ratings in A. A mapping selects the RES columns by name (in its order; other columns
        are ignored); a sequence takes every column after ``demand_a`` in file order and must
        have one rating per column.
    dt_s : float, default 1.0
        Step of the lazy arrays of the result.
    duration_s : float or None, default None
        Sampled duration of the lazy arrays; None means the whole file.

    Returns
    -------
    DayProfiles

    Raises
    ------
    ConfigError
        For a missing file, missing columns, non-numeric cells, non-monotone time, NaN or
        negative values, or RES values above their rating.
    """
    p = Path(path)
    text = read_text_file(p, "path: profile CSV", max_bytes=MAX_CSV_BYTES)
    rows = [r for r in csv.reader(io.StringIO(text, newline="")) if r and any(c.strip() for c in r)]
    if not rows:
        raise ConfigError(f"path: {str(p)!r} is empty; expected header time_s,demand_a,...")
    header = [c.strip() for c in rows[0]]
    for required in ("time_s", "demand_a"):
        if required not in header:
            raise ConfigError(f"{p.name}: missing column {required!r} (header: {header})")
    if len(set(header)) != len(header):
        raise ConfigError(f"{p.name}: duplicate column names in header {header}")
    if isinstance(res_max_a, Mapping):
        names = [str(n) for n in res_max_a]
        for n in names:
            if n not in header:
                raise ConfigError(f"{p.name}: missing column {n!r} (header: {header})")
        ratings = [res_max_a[n] for n in names]
    else:
        names = header[header.index("demand_a") + 1 :]
        ratings = list(res_max_a)
        if len(ratings) != len(names):
            raise ConfigError(
                f"res_max_a: {len(ratings)} ratings for {len(names)} RES columns {names}"
            )
    ratings = [_positive(f"res_max_a[{n}]", r) for n, r in zip(names, ratings, strict=True)]
    columns = ["time_s", "demand_a", *names]
    idx = [header.index(c) for c in columns]
    data = np.empty((len(rows) - 1, len(columns)))
    for r, row in enumerate(rows[1:]):
        for j, (c, i) in enumerate(zip(columns, idx, strict=True)):
            cell = row[i].strip() if i < len(row) else ""
            try:
                data[r, j] = float(cell)
            except ValueError:
                raise ConfigError(
                    f"{p.name}: column {c!r} row {r + 2}: {cell!r} is not a number"
                ) from None
    return DayProfiles(
        knots_s=data[:, 0],
        demand_knots_a=data[:, 1],
        res_knots_a=data[:, 2:].reshape(len(data), len(names)),
        res_names=tuple(names),
        res_max_a=np.array(ratings, dtype=float),
        dt_s=dt_s,
        duration_s=duration_s,
        description=f"CSV {p.name}",
    )
