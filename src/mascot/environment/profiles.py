"""Daily demand and renewable (RES) current profiles for the 48 V islanded DC microgrid (ch. 8).

All profiles are currents in A at the 48 V common bus. A profile is stored as piecewise-linear
*knots* (`knots_s`, `demand_knots_a`, `res_knots_a`): `DayProfiles.at` evaluates it at arbitrary
times and `DayProfiles.sample` (or the lazy attributes `time_s`, `demand_a`, `res_available_a`)
returns arrays on a regular grid, so a full day at 1 ms never has to be held in memory at once.

This module holds the container and the argument checks its sources share; the days come from:

* `mascot.environment.real_day`: measured weather and a standard household load (pvlib TMY3
  and demandlib VDI 4655, data that installs with PyPI packages);
* `mascot.environment.synthetic_days`: seeded smooth days like the thesis' Examples 1 and 2;
* `mascot.environment.profile_csv`: knots read from and written to CSV.

Error messages name the argument of the function that was called (`duration_s`, `path`);
a scenario checks its keys first (`mascot.systems.microgrid.schema`) and reports a CSV's
problems under `profiles.file` (`mascot.systems.microgrid.build`), so a scenario's errors
name its dotted keys. The messages a valid scenario can still reach from here (a missing
optional package, a day without demand) name theirs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from mascot.errors import ConfigError

__all__ = ["MAX_SAMPLES", "V_BUS_NOM", "DayProfiles"]

V_BUS_NOM = 48.0
"""Nominal bus voltage in V used to convert powers to currents (thesis Table 8.1)."""

MAX_SAMPLES = 20_000_000
"""Largest T * (M + 1) that `DayProfiles.sample` materialises (160 MB of float64)."""

_DAY_S = 86_400.0
_KNOT_DT_S = 60.0


# --------------------------------------------------------------------------------------------
# DayProfiles
# --------------------------------------------------------------------------------------------


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class DayProfiles:
    """Demand and MPPT-available RES currents as piecewise-linear functions of time.

    Parameters
    ----------
    knots_s : numpy.ndarray, shape (K,)
        Knot times in s, strictly increasing, K >= 2.
    demand_knots_a : numpy.ndarray, shape (K,)
        Household demand current at the knots, A (>= 0).
    res_knots_a : numpy.ndarray, shape (K, M)
        Current each RES unit can deliver in MPPT mode at the knots, A, in [0, res_max_a].
    res_names : tuple of str, length M
        Unique names of the RES units, e.g. ``("pv1", "pv2", "wind")``.
    res_max_a : numpy.ndarray, shape (M,)
        Rated (maximum) current of each RES unit, A (> 0), used by load sharing (8.9).
    dt_s : float, default 1.0
        Sampling step in s of the lazy attributes `time_s`, `demand_a`, `res_available_a`.
    duration_s : float or None, default None
        Sampled duration in s of the lazy attributes; None means the knot span.
    description : str, default ""
        Human-readable provenance (data source, day, house type).

    Notes
    -----
    The arrays are copied to read-only float64 arrays and `validate` runs on construction, so a
    `DayProfiles` is always valid. Between knots values are linear interpolations, hence they
    stay within the range of the two neighbouring knots (and within [0, res_max_a]).
    """

    knots_s: np.ndarray
    demand_knots_a: np.ndarray
    res_knots_a: np.ndarray
    res_names: tuple[str, ...]
    res_max_a: np.ndarray
    dt_s: float = 1.0
    duration_s: float | None = None
    description: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "knots_s", _readonly(self.knots_s))
        object.__setattr__(self, "demand_knots_a", _readonly(self.demand_knots_a))
        object.__setattr__(self, "res_knots_a", _readonly(self.res_knots_a))
        object.__setattr__(self, "res_max_a", _readonly(self.res_max_a))
        object.__setattr__(self, "res_names", tuple(str(n) for n in self.res_names))
        object.__setattr__(self, "dt_s", float(self.dt_s))
        if self.duration_s is not None:
            object.__setattr__(self, "duration_s", float(self.duration_s))
        self.validate()

    # ---------------------------------------------------------------- checks

    def validate(self) -> None:
        """Check shapes, finiteness, signs, ratings and the sampling settings.

        Raises
        ------
        ConfigError
            If lengths mismatch, a value is NaN/inf or negative, a RES value exceeds its rating,
            knot times are not strictly increasing, or `dt_s` / `duration_s` are invalid. The
            message names the column and, for values, the first bad time.
        """
        t = self.knots_s
        if t.ndim != 1 or t.size < 2:
            raise ConfigError(f"profiles.time_s: need a 1-D array of >= 2 times, got {t.shape}")
        k = t.size
        if self.demand_knots_a.shape != (k,):
            raise ConfigError(
                f"profiles.demand_a: shape {self.demand_knots_a.shape} does not match time_s ({k},)"
            )
        m = len(self.res_names)
        if self.res_knots_a.shape != (k, m):
            raise ConfigError(
                f"profiles.res_available_a: shape {self.res_knots_a.shape} does not match "
                f"(len(time_s), len(res_names)) = ({k}, {m})"
            )
        if self.res_max_a.shape != (m,):
            raise ConfigError(
                f"profiles.res_max_a: shape {self.res_max_a.shape} does not match "
                f"len(res_names) = {m}"
            )
        if len(set(self.res_names)) != m:
            raise ConfigError(f"profiles.res_names: names must be unique, got {self.res_names}")
        bad = ~np.isfinite(t)
        if bad.any():
            i = int(np.argmax(bad))
            raise ConfigError(f"profiles.time_s: {t[i]} at row {i}; times must be finite")
        step = np.diff(t)
        if (step <= 0).any():
            i = int(np.argmax(step <= 0)) + 1
            raise ConfigError(
                f"profiles.time_s: not strictly increasing at row {i} (t={t[i]:g} s after "
                f"{t[i - 1]:g} s)"
            )
        for j, name in enumerate(self.res_names):
            r = float(self.res_max_a[j])
            if not (math.isfinite(r) and r > 0):
                raise ConfigError(f"profiles.res_max_a[{name}]: {r} must be finite and > 0")
        columns = [("demand_a", self.demand_knots_a)]
        columns += [(n, self.res_knots_a[:, j]) for j, n in enumerate(self.res_names)]
        for name, col in columns:
            bad = ~np.isfinite(col) | (col < 0)
            if bad.any():
                i = int(np.argmax(bad))
                what = "NaN" if np.isnan(col[i]) else f"{col[i]:g}"
                raise ConfigError(
                    f"profiles.{name}: {what} at t={t[i]:g} s; profiles must be finite and >= 0"
                )
        for j, name in enumerate(self.res_names):
            over = self.res_knots_a[:, j] > self.res_max_a[j]
            if over.any():
                i = int(np.argmax(over))
                raise ConfigError(
                    f"profiles.{name}: {self.res_knots_a[i, j]:g} A at t={t[i]:g} s exceeds "
                    f"res_max_a={self.res_max_a[j]:g} A"
                )
        self._grid(self.dt_s, self.duration_s, None)

    # ------------------------------------------------------------ evaluation

    @property
    def span_s(self) -> float:
        """Time covered by the knots, ``knots_s[-1] - knots_s[0]``, s."""
        return float(self.knots_s[-1] - self.knots_s[0])

    @property
    def n_res(self) -> int:
        """Number M of RES units."""
        return len(self.res_names)

    def at(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Evaluate the profiles at arbitrary times by linear interpolation between knots.

        Parameters
        ----------
        t : array_like, shape S
            Times in s within ``[knots_s[0], knots_s[-1]]``.

        Returns
        -------
        demand_a : numpy.ndarray, shape S
            Demand current, A.
        res_available_a : numpy.ndarray, shape S + (M,)
            MPPT-available current of each RES unit, A.

        Raises
        ------
        ConfigError
            If a time is NaN or outside the knot span.
        """
        tt = np.asarray(t, dtype=float)
        kt = self.knots_s
        flat = tt.ravel()
        bad = ~((flat >= kt[0]) & (flat <= kt[-1]))
        if bad.any():
            raise ConfigError(
                f"t: {flat[np.argmax(bad)]:g} s is outside the profile span "
                f"[{kt[0]:g}, {kt[-1]:g}] s"
            )
        i = np.clip(np.searchsorted(kt, flat, side="right") - 1, 0, kt.size - 2)
        w = (flat - kt[i]) / (kt[i + 1] - kt[i])
        demand = _lerp(self.demand_knots_a[i], self.demand_knots_a[i + 1], w)
        res = _lerp(self.res_knots_a[i], self.res_knots_a[i + 1], w[:, None])
        return demand.reshape(tt.shape), res.reshape(tt.shape + (self.n_res,))

    def _grid(
        self, dt_s: float, duration_s: float | None, start_s: float | None
    ) -> tuple[float, int]:
        """Validated (start, T) of the grid ``start + k dt_s, k < T``."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ConfigError(f"dt_s: {dt_s} must be finite and > 0")
        t0 = float(self.knots_s[0]) if start_s is None else float(start_s)
        end = float(self.knots_s[-1])
        if not (math.isfinite(t0) and self.knots_s[0] <= t0 < end):
            raise ConfigError(f"start_s: {t0} must lie in [{self.knots_s[0]:g}, {end:g}) s")
        dur = end - t0 if duration_s is None else float(duration_s)
        if not (math.isfinite(dur) and dur > 0):
            raise ConfigError(f"duration_s: {dur} must be finite and > 0")
        if t0 + dur > end * (1 + 1e-12) + 1e-9:
            raise ConfigError(
                f"duration_s: {dur:g} s from t={t0:g} s exceeds the profile end {end:g} s"
            )
        n = max(int(math.floor(dur / dt_s + 1e-9)), 1)
        return t0, n

    def sample(
        self,
        dt_s: float | None = None,
        duration_s: float | None = None,
        *,
        start_s: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sample the profiles on the regular grid ``t_k = start_s + k dt_s``, k = 0..T-1.

        Parameters
        ----------
        dt_s : float or None
            Step in s; None uses ``self.dt_s``.
        duration_s : float or None
            Sampled duration in s, ``T = floor(duration_s / dt_s)`` (the end is excluded); None
            uses ``self.duration_s`` or, if that is None too, the rest of the knot span.
        start_s : float or None
            First sample time in s; None means ``knots_s[0]``.

        Returns
        -------
        time_s : numpy.ndarray, shape (T,)
            Sample times, s.
        demand_a : numpy.ndarray, shape (T,)
            Demand current, A.
        res_available_a : numpy.ndarray, shape (T, M)
            MPPT-available current of each RES unit, A.

        Raises
        ------
        ConfigError
            For a bad step or duration, or when ``T * (M + 1) > MAX_SAMPLES``: then evaluate
            chunks of times with `at` instead.
        """
        dt = self.dt_s if dt_s is None else float(dt_s)
        dur = self.duration_s if duration_s is None else duration_s
        t0, n = self._grid(dt, dur, start_s)
        if n * (self.n_res + 1) > MAX_SAMPLES:
            raise ConfigError(
                f"dt_s: {n} samples x {self.n_res + 1} columns exceed {MAX_SAMPLES:,} values; "
                "use a larger dt_s, a shorter duration_s or DayProfiles.at(t) on chunks"
            )
        time_s = np.minimum(t0 + dt * np.arange(n, dtype=float), float(self.knots_s[-1]))
        demand, res = self.at(time_s)
        for a in (time_s, demand, res):
            a.setflags(write=False)
        return time_s, demand, res

    @cached_property
    def _sampled(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.sample()

    @property
    def time_s(self) -> np.ndarray:
        """Sample times ``k dt_s`` from ``knots_s[0]`` over `duration_s`, s, shape (T,)."""
        return self._sampled[0]

    @property
    def demand_a(self) -> np.ndarray:
        """Demand current at `time_s`, A, shape (T,)."""
        return self._sampled[1]

    @property
    def res_available_a(self) -> np.ndarray:
        """MPPT-available RES currents at `time_s`, A, shape (T, M)."""
        return self._sampled[2]

    @property
    def error_a(self) -> np.ndarray:
        """``I_error = demand - sum(RES)`` at `time_s` (thesis Eq. 8.8), A, shape (T,)."""
        return self.demand_a - self.res_available_a.sum(axis=1)


def _lerp(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``a + w (b - a)`` clipped to the segment range so rounding never leaves it."""
    v = a + w * (b - a)
    return np.clip(v, np.minimum(a, b), np.maximum(a, b))


# --------------------------------------------------------------------------------------------
# Argument checks shared by the profile sources (real_day, synthetic_days, profile_csv)
# --------------------------------------------------------------------------------------------


def _positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: {value!r} is not a number") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ConfigError(f"{name}: {value!r} must be finite and {'>=' if allow_zero else '>'} 0")
    return v


def _pv_ratings(pv_max_a: Sequence[float]) -> list[float]:
    try:
        values = list(pv_max_a)
    except TypeError:
        raise ConfigError(f"pv_max_a: {pv_max_a!r} must be a sequence of ratings in A") from None
    if not values:
        raise ConfigError("pv_max_a: need at least one PV unit")
    return [_positive(f"pv_max_a[{i}]", v) for i, v in enumerate(values)]


def _knot_times(duration_s: float) -> np.ndarray:
    """1-minute knots covering [0, duration_s]."""
    n = int(math.ceil(duration_s / _KNOT_DT_S - 1e-9))
    return _KNOT_DT_S * np.arange(n + 1, dtype=float)
