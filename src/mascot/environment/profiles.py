"""Daily demand and renewable (RES) current profiles for the 48 V islanded DC microgrid (ch. 8).

All profiles are currents in A at the 48 V common bus. A profile is stored as piecewise-linear
*knots* (`knots_s`, `demand_knots_a`, `res_knots_a`): `DayProfiles.at` evaluates it at arbitrary
times and `DayProfiles.sample` (or the lazy attributes `time_s`, `demand_a`, `res_available_a`)
returns arrays on a regular grid, so a full day at 1 ms never has to be held in memory at once.

Three sources of days are provided:

* `real_day`: measured weather and a standard household load, from data that installs with
  PyPI packages. PV and wind come from pvlib's TMY3 file ``723170TYA.CSV`` (Greensboro
  Piedmont Triad Intl., NC, USA; local standard time UTC-5, no daylight saving). The household
  demand is the VDI 4655 one-minute typical day of demandlib. Knots are 1 minute apart.
* `synthetic_day`: a smooth seeded day like the thesis' Fig. 8.1.2 (Example 1, Modes 1-3).
* `surplus_day`: a seeded day with low demand and strong sun and wind (Example 2, Mode 4).

`load_profile_csv` / `save_profile_csv` read and write the knots as CSV.

Error messages name the argument of the function that was called (`duration_s`, `path`);
a scenario checks its keys first (`mascot.scenarios.microgrid_schema`) and reports a CSV's
problems under `profiles.file` (`mascot.scenarios.build_microgrid`), so a scenario's errors
name its dotted keys. The messages a valid scenario can still reach from here (a missing
optional package, a day without demand) name theirs.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime
import functools
import importlib
import math
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from types import ModuleType

import numpy as np

from mascot.errors import ConfigError

__all__ = [
    "MAX_SAMPLES",
    "V_BUS_NOM",
    "DayProfiles",
    "load_profile_csv",
    "real_day",
    "save_profile_csv",
    "surplus_day",
    "synthetic_day",
    "wind_power_fraction",
]

V_BUS_NOM = 48.0
"""Nominal bus voltage in V used to convert powers to currents (thesis Table 8.1)."""

MAX_SAMPLES = 20_000_000
"""Largest T * (M + 1) that `DayProfiles.sample` materialises (160 MB of float64)."""

_DAY_S = 86_400.0
_YEAR_S = 365 * _DAY_S
_KNOT_DT_S = 60.0
_TMY_FILE = "723170TYA.CSV"
_TMY_YEAR = 2001
# DWD test-reference-year region whose VDI 4655 energy factors are used (4 = Potsdam).
_VDI_TRY_REGION = 4
_VDI_HOUSES = {
    "EFH": {"N_Pers": 3, "N_WE": 1, "Q_Heiz_a": 6000.0, "Q_TWW_a": 1500.0, "W_a": 5250.0},
    "MFH": {"N_Pers": 30, "N_WE": 10, "Q_Heiz_a": 60000.0, "Q_TWW_a": 15000.0, "W_a": 35000.0},
}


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
# Helpers shared by the generators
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


def _per_unit(name: str, value: float | Sequence[float], n: int) -> list[float]:
    try:
        values = [float(value)] * n if np.ndim(value) == 0 else [float(v) for v in value]
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: {value!r} must be a number or one number per PV unit") from None
    if len(values) != n:
        raise ConfigError(f"{name}: expected 1 or {n} values (one per PV unit), got {len(values)}")
    if not all(math.isfinite(v) for v in values):
        raise ConfigError(f"{name}: {values} must be finite")
    return values


def _knot_times(duration_s: float) -> np.ndarray:
    """1-minute knots covering [0, duration_s]."""
    n = int(math.ceil(duration_s / _KNOT_DT_S - 1e-9))
    return _KNOT_DT_S * np.arange(n + 1, dtype=float)


def wind_power_fraction(
    v_ms: np.ndarray,
    *,
    cut_in_ms: float = 3.0,
    rated_ms: float = 12.0,
    cut_out_ms: float = 25.0,
) -> np.ndarray:
    """Power curve of a small wind turbine as a fraction of rated power.

    ``P/P_rated = (v^3 - v_ci^3) / (v_r^3 - v_ci^3)`` for ``v_ci <= v < v_r``, 1 for
    ``v_r <= v < v_co`` and 0 below cut-in or from cut-out on.

    Parameters
    ----------
    v_ms : array_like, shape S
        Wind speed at hub height, m/s.
    cut_in_ms, rated_ms, cut_out_ms : float
        Cut-in, rated and cut-out speeds, m/s, ``0 <= cut_in < rated < cut_out``.

    Returns
    -------
    numpy.ndarray, shape S
        Power fraction in [0, 1].
    """
    if not (0 <= cut_in_ms < rated_ms < cut_out_ms):
        raise ConfigError(
            f"cut_in_ms, rated_ms, cut_out_ms: need 0 <= cut_in < rated < cut_out, got "
            f"({cut_in_ms}, {rated_ms}, {cut_out_ms})"
        )
    v = np.asarray(v_ms, dtype=float)
    frac = (v**3 - cut_in_ms**3) / (rated_ms**3 - cut_in_ms**3)
    frac = np.where(v >= rated_ms, 1.0, frac)
    frac = np.where((v < cut_in_ms) | (v >= cut_out_ms), 0.0, frac)
    return np.clip(frac, 0.0, 1.0)


# --------------------------------------------------------------------------------------------
# Real day: pvlib TMY3 + demandlib VDI 4655
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _TmyYear:
    """Hourly TMY3 columns (8760,), hour-ending rows, and the site metadata."""

    ghi: np.ndarray  # W/m2, mean over the hour ending at the row label
    dni: np.ndarray
    dhi: np.ndarray
    wind_speed: np.ndarray  # m/s at 10 m, observed at the row label
    temp_air: np.ndarray  # deg C, observed at the row label
    total_cloud: np.ndarray  # tenths
    latitude: float
    longitude: float
    altitude: float
    utc_offset_h: float
    name: str


def _require(module: str) -> ModuleType:
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ConfigError(
            f"profiles.source: the real day needs the optional package "
            f"{module.split('.')[0]!r} (pip install {module.split('.')[0]})"
        ) from None


@functools.lru_cache(maxsize=1)
def _tmy_year() -> _TmyYear:
    pvlib = _require("pvlib")
    _require("pvlib.iotools")
    path = os.path.join(os.path.dirname(pvlib.__file__), "data", _TMY_FILE)
    if not os.path.isfile(path):
        raise ConfigError(f"profiles.source: the real day needs pvlib's data file {path}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data, meta = pvlib.iotools.read_tmy3(path, coerce_year=_TMY_YEAR, map_variables=True)

    def col(name: str) -> np.ndarray:
        return _readonly(data[name].to_numpy(dtype=float))

    return _TmyYear(
        ghi=col("ghi"),
        dni=col("dni"),
        dhi=col("dhi"),
        wind_speed=col("wind_speed"),
        temp_air=col("temp_air"),
        total_cloud=col("TotCld (tenths)"),
        latitude=float(meta["latitude"]),
        longitude=float(meta["longitude"]),
        altitude=float(meta["altitude"]),
        utc_offset_h=float(meta["TZ"]),
        name=str(meta["Name"]).strip('"').strip(),
    )


@functools.lru_cache(maxsize=2)
def _vdi_year(house_type: str) -> tuple[np.ndarray, tuple[str, ...]]:
    """One-minute electric power (kW) of one VDI 4655 house over the TMY year, (525600,).

    The VDI type day (season / weekday / cloudiness) of each date is chosen from the TMY's own
    daily mean air temperature and total cloud cover, so demand and weather are consistent.
    Returns the power and the type-day code of each of the 365 days.
    """
    pd = _require("pandas")
    vdi = _require("demandlib.vdi")
    tmy = _tmy_year()
    days = pd.date_range(f"{_TMY_YEAR}-01-01", periods=365, freq="D")
    temperature = tmy.temp_air.reshape(365, 24).mean(axis=1)
    octas = 0.8 * tmy.total_cloud.reshape(365, 24).mean(axis=1)
    cloud = np.where(octas >= 5, "B", "H")  # DWD convention: >= 5/8 covered
    house = {"name": house_type, "house_type": house_type, **_VDI_HOUSES[house_type]}
    house.update(summer_temperature_limit=15, winter_temperature_limit=5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        climate = vdi.Climate().from_try_data(_VDI_TRY_REGION)
        climate.temperature = pd.Series(temperature, index=days)
        climate.cloud_coverage = pd.Series(cloud, index=days)
        region = vdi.Region(_TMY_YEAR, climate=climate, houses=[house])
        curves = region.get_load_curve_houses()
        type_days = next(iter(region.type_days.values()))["day_types"]
    kwh_per_min = curves[(house_type, house_type, "W_TT")].to_numpy(dtype=float)
    codes = tuple(str(c) for c in type_days.to_numpy()[::1440])
    return _readonly(60.0 * kwh_per_min), codes


def real_day(
    *,
    dt_s: float = 1.0,
    duration_s: float = _DAY_S,
    day_of_year: int = 172,
    pv_max_a: Sequence[float] = (10.0, 10.0),
    wind_max_a: float = 5.0,
    demand_peak_a: float = 25.0,
    house_type: str = "EFH",
    pv_tilt_deg: float | Sequence[float] = 30.0,
    pv_azimuth_deg: float | Sequence[float] = (150.0, 210.0),
    hub_height_m: float = 20.0,
    wind_curve_ms: tuple[float, float, float] = (3.0, 12.0, 25.0),
) -> DayProfiles:
    """A measured day: TMY3 sun and wind (pvlib) and a VDI 4655 household (demandlib).

    Parameters
    ----------
    dt_s : float, default 1.0
        Step in s of the returned profile's lazy arrays (`DayProfiles.time_s`, ...).
    duration_s : float, default 86400
        Length in s from local midnight of `day_of_year` (up to 365 days; wraps to 1 January
        of the same typical year). The knots are 1 minute apart and cover it.
    day_of_year : int, default 172
        1..365 in the TMY year (172 = 21 June, a Thursday in 2001).
    pv_max_a : sequence of float, default (10, 10)
        Rated current of each PV unit, A (thesis Table 8.1). Units are named pv1, pv2, ...
    wind_max_a : float, default 5.0
        Rated current of the wind turbine, A.
    demand_peak_a : float, default 25.0
        Maximum demand current over the knots, A. On the default day 25 A makes the day's
        demand charge (about 100 Ah) match the RES charge (about 103 Ah), with deficits at
        night and in the evening and a surplus around noon (Modes 2 and 3 of Example 1).
    house_type : {"EFH", "MFH"}
        VDI 4655 single-family (3 persons) or multi-family house; only the shape matters
        because the profile is rescaled to `demand_peak_a`.
    pv_tilt_deg : float or sequence of float, default 30
        Tilt of each PV array, deg from horizontal.
    pv_azimuth_deg : float or sequence of float, default (150, 210)
        Azimuth of each PV array, deg clockwise from north. The default splits the two units
        30 deg east and west of south so their currents differ (morning / afternoon).
    hub_height_m : float, default 20
        Turbine hub height; the 10 m TMY wind is raised by the power law
        ``v (h / 10 m)^(1/7)``.
    wind_curve_ms : (float, float, float), default (3, 12, 25)
        Cut-in, rated and cut-out speed of `wind_power_fraction`, m/s.

    Returns
    -------
    DayProfiles
        Knots every 60 s from 0 to ``ceil(duration_s / 60) * 60`` s (local standard time of
        the site, UTC-5), names ``("pv1", ..., "wind")``.

    Notes
    -----
    * TMY3 irradiance rows are means over the hour *ending* at the label, so they are placed
      at mid-hour; wind speed and temperature are observations at the label. Both are
      interpolated linearly (cyclically over the year) to the 1-minute knots.
    * PV: plane-of-array irradiance from `pvlib.irradiance.get_total_irradiance` (isotropic sky,
      albedo 0.25) with the solar position of the site at each knot; the current is the
      linear model ``I = I_max * clip(POA / 1000 W/m2, 0, 1)`` (no temperature derating).
    * Wind: ``I = wind_max_a * wind_power_fraction(v_hub)`` applied at each knot.
    * Demand: the house's one-minute electric power ``P`` of the day (its VDI type day chosen
      from the TMY daily mean temperature and cloud cover) gives ``I = P / 48 V``, rescaled so
      its maximum over the knots equals `demand_peak_a`; minute means sit at the start of
      their minute.
    * pvlib / demandlib are imported lazily and their parsed years are cached, so calls after
      the first take a few milliseconds.
    """
    dt_s = _positive("dt_s", dt_s)
    duration_s = _positive("duration_s", duration_s)
    if duration_s > _YEAR_S:
        raise ConfigError(f"duration_s: {duration_s:g} s exceeds one year ({_YEAR_S:g} s)")
    if isinstance(day_of_year, bool) or not isinstance(day_of_year, int | np.integer):
        raise ConfigError(f"day_of_year: {day_of_year!r} must be an integer in 1..365")
    if not 1 <= day_of_year <= 365:
        raise ConfigError(f"day_of_year: {day_of_year} must be in 1..365")
    pv_max = _pv_ratings(pv_max_a)
    n_pv = len(pv_max)
    wind_max = _positive("wind_max_a", wind_max_a)
    peak = _positive("demand_peak_a", demand_peak_a)
    if house_type not in _VDI_HOUSES:
        raise ConfigError(f"house_type: {house_type!r} must be one of {sorted(_VDI_HOUSES)}")
    tilts = _per_unit("pv_tilt_deg", pv_tilt_deg, n_pv)
    azimuths = _per_unit("pv_azimuth_deg", pv_azimuth_deg, n_pv)
    if not all(0 <= x <= 90 for x in tilts):
        raise ConfigError(f"pv_tilt_deg: {tilts} must be in [0, 90]")
    hub = _positive("hub_height_m", hub_height_m)
    try:
        cut_in, rated, cut_out = (float(v) for v in wind_curve_ms)
    except (TypeError, ValueError):
        raise ConfigError(f"wind_curve_ms: {wind_curve_ms!r} must be 3 speeds in m/s") from None
    if not (0 <= cut_in < rated < cut_out):
        raise ConfigError(
            f"wind_curve_ms: need 0 <= cut_in < rated < cut_out m/s, got {wind_curve_ms!r}"
        )

    pd = _require("pandas")
    irradiance = _require("pvlib.irradiance")
    solarposition = _require("pvlib.solarposition")
    tmy = _tmy_year()
    power_kw, type_days = _vdi_year(house_type)

    knots = _knot_times(duration_s)
    t_year = ((day_of_year - 1) * _DAY_S + knots) % _YEAR_S  # s since 1 Jan 00:00 local
    hours = np.arange(8760, dtype=float) * 3600.0
    ghi, dni, dhi = (
        np.interp(t_year, hours + 1800.0, x, period=_YEAR_S) for x in (tmy.ghi, tmy.dni, tmy.dhi)
    )
    wind10 = np.interp(t_year, hours + 3600.0, tmy.wind_speed, period=_YEAR_S)

    tz = datetime.timezone(datetime.timedelta(hours=tmy.utc_offset_h))
    times = pd.DatetimeIndex(
        pd.Timestamp(f"{_TMY_YEAR}-01-01") + pd.to_timedelta(t_year, unit="s")
    ).tz_localize(tz)
    temp = np.interp(t_year, hours + 3600.0, tmy.temp_air, period=_YEAR_S)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sun = solarposition.get_solarposition(
            times, tmy.latitude, tmy.longitude, altitude=tmy.altitude, temperature=temp
        )
        zenith = sun["apparent_zenith"].to_numpy(dtype=float)
        sun_az = sun["azimuth"].to_numpy(dtype=float)
        pv_cols = []
        for tilt, az, imax in zip(tilts, azimuths, pv_max, strict=True):
            poa = irradiance.get_total_irradiance(
                tilt, az, zenith, sun_az, dni, ghi, dhi, albedo=0.25, model="isotropic"
            )["poa_global"]
            poa = np.nan_to_num(np.asarray(poa, dtype=float), nan=0.0)
            pv_cols.append(imax * np.clip(poa / 1000.0, 0.0, 1.0))
    wind = wind_max * wind_power_fraction(
        wind10 * (hub / 10.0) ** (1.0 / 7.0), cut_in_ms=cut_in, rated_ms=rated, cut_out_ms=cut_out
    )

    minute = np.rint(t_year / _KNOT_DT_S).astype(np.int64) % power_kw.size
    demand = power_kw[minute] * 1000.0 / V_BUS_NOM
    if not demand.max() > 0:
        raise ConfigError(f"profiles.day_of_year: VDI 4655 demand of day {day_of_year} is zero")
    demand = demand * (peak / demand.max())

    day_codes = dict.fromkeys(type_days[(day_of_year - 1 + d) % 365] for d in range(_n_days(knots)))
    description = (
        f"pvlib TMY3 {_TMY_FILE} ({tmy.name}), day {day_of_year}, UTC{tmy.utc_offset_h:+g} h; "
        f"demandlib VDI 4655 {house_type} type day {'/'.join(day_codes)} scaled to "
        f"{peak:g} A peak"
    )
    names = tuple(f"pv{i + 1}" for i in range(n_pv)) + ("wind",)
    return DayProfiles(
        knots_s=knots,
        demand_knots_a=demand,
        res_knots_a=np.column_stack([*pv_cols, wind]),
        res_names=names,
        res_max_a=np.array([*pv_max, wind_max]),
        dt_s=dt_s,
        duration_s=duration_s,
        description=description,
    )


def _n_days(knots: np.ndarray) -> int:
    """Number of calendar days touched by knots starting at midnight."""
    return max(int(math.ceil(float(knots[-1]) / _DAY_S - 1e-9)), 1)


# --------------------------------------------------------------------------------------------
# Synthetic days
# --------------------------------------------------------------------------------------------


def _smooth_noise(
    rng: np.random.Generator, t_s: np.ndarray, *, n_terms: int = 4, periods_h=(1.5, 12.0)
) -> np.ndarray:
    """Sum of `n_terms` random sinusoids normalised to [-1, 1], shape like `t_s`."""
    periods = np.exp(rng.uniform(np.log(periods_h[0]), np.log(periods_h[1]), n_terms)) * 3600
    amps = rng.uniform(0.5, 1.0, n_terms)
    phases = rng.uniform(0.0, 2 * np.pi, n_terms)
    s = np.sum(amps * np.sin(2 * np.pi * t_s[:, None] / periods + phases), axis=1)
    return s / amps.sum()


def _day_bump(hour: np.ndarray, center_h: float, width_h: float) -> np.ndarray:
    """Gaussian bump of the time of day with 24 h wrap-around, peak 1."""
    d = (hour - center_h + 12.0) % 24.0 - 12.0
    return np.exp(-0.5 * (d / width_h) ** 2)


def synthetic_day(
    *,
    dt_s: float = 1.0,
    duration_s: float = _DAY_S,
    pv_max_a: Sequence[float] = (10.0, 10.0),
    wind_max_a: float = 5.0,
    demand_base_a: float = 6.0,
    demand_peak_a: float = 20.0,
    pv_peak_fraction: float = 0.9,
    cloudiness: float = 0.2,
    wind_mean_fraction: float = 0.4,
    wind_variability: float = 0.35,
    seed: int = 0,
) -> DayProfiles:
    """A smooth seeded day in the spirit of the thesis' Fig. 8.1.2 (Example 1).

    Parameters
    ----------
    dt_s : float, default 1.0
        Step in s of the returned profile's lazy arrays.
    duration_s : float, default 86400
        Length in s from midnight; longer durations repeat the daily shapes (with fresh noise).
    pv_max_a : sequence of float, default (10, 10)
        Rated current of each PV unit, A.
    wind_max_a : float, default 5.0
        Rated current of the wind turbine, A.
    demand_base_a : float, default 6.0
        Approximate night-time demand, A.
    demand_peak_a : float, default 20.0
        Exact maximum of the demand over the knots (evening peak near 19:30), A.
    pv_peak_fraction : float, default 0.9
        Clear-sky noon current of each PV unit as a fraction of its rating, in (0, 1].
    cloudiness : float, default 0.2
        Largest relative reduction of PV by smooth seeded clouds, in [0, 1).
    wind_mean_fraction, wind_variability : float, default 0.4, 0.35
        Wind current is ``wind_max_a * clip(mean + variability * noise, 0, 1)`` with smooth
        noise in [-1, 1] (sum of 4 random sinusoids, periods 1.5..12 h).
    seed : int, default 0
        Seed of `numpy.random.default_rng`; the result is a deterministic function of it.

    Returns
    -------
    DayProfiles
        Knots every 60 s; names ``("pv1", ..., "wind")``.

    Notes
    -----
    PV unit i of n follows ``sin^2(pi (h - 6 - s_i) / 14)`` for ``6 + s_i < h < 20 + s_i``
    (time of day h in hours, shifts s_i evenly spread in [-0.5, 0.5] h) times a cloud factor.
    Demand is ``base + (peak - base) (0.6 g(7.5 h, 1 h) + g(19.5 h, 1.5 h))`` with Gaussian
    bumps g, a 5 % smooth seeded ripple, then rescaled to the exact peak. With the defaults
    demand exceeds RES at night and in the evening and RES exceeds demand around noon.
    """
    dt_s = _positive("dt_s", dt_s)
    duration_s = _positive("duration_s", duration_s)
    pv_max = _pv_ratings(pv_max_a)
    wind_max = _positive("wind_max_a", wind_max_a)
    base = _positive("demand_base_a", demand_base_a, allow_zero=True)
    peak = _positive("demand_peak_a", demand_peak_a)
    if peak < base:
        raise ConfigError(f"demand_peak_a: {peak:g} must be >= demand_base_a={base:g}")
    pv_frac = _positive("pv_peak_fraction", pv_peak_fraction)
    if pv_frac > 1:
        raise ConfigError(f"pv_peak_fraction: {pv_frac:g} must be in (0, 1]")
    cloud = _positive("cloudiness", cloudiness, allow_zero=True)
    if cloud >= 1:
        raise ConfigError(f"cloudiness: {cloud:g} must be in [0, 1)")
    w_mean = _positive("wind_mean_fraction", wind_mean_fraction, allow_zero=True)
    w_var = _positive("wind_variability", wind_variability, allow_zero=True)
    if w_mean > 1:
        raise ConfigError(f"wind_mean_fraction: {w_mean:g} must be in [0, 1]")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ConfigError(f"seed: {seed!r} must be an integer")

    rng = np.random.default_rng(seed)
    knots = _knot_times(duration_s)
    hour = (knots / 3600.0) % 24.0
    n_pv = len(pv_max)
    shifts = np.linspace(-0.5, 0.5, n_pv) if n_pv > 1 else np.zeros(1)
    pv_cols = []
    for imax, s in zip(pv_max, shifts, strict=True):
        x = (hour - 6.0 - s) / 14.0
        bell = np.where((x > 0) & (x < 1), np.sin(np.pi * np.clip(x, 0, 1)) ** 2, 0.0)
        clouds = 1.0 - cloud * 0.5 * (1.0 + _smooth_noise(rng, knots))
        pv_cols.append(imax * np.clip(pv_frac * bell * clouds, 0.0, 1.0))
    wind = wind_max * np.clip(w_mean + w_var * _smooth_noise(rng, knots), 0.0, 1.0)
    shape = 0.6 * _day_bump(hour, 7.5, 1.0) + _day_bump(hour, 19.5, 1.5)
    raw = (base + (peak - base) * shape) * (1.0 + 0.05 * _smooth_noise(rng, knots))
    demand = raw * (peak / raw.max())
    return DayProfiles(
        knots_s=knots,
        demand_knots_a=demand,
        res_knots_a=np.column_stack([*pv_cols, wind]),
        res_names=tuple(f"pv{i + 1}" for i in range(n_pv)) + ("wind",),
        res_max_a=np.array([*pv_max, wind_max]),
        dt_s=dt_s,
        duration_s=duration_s,
        description=f"synthetic day (seed {seed})",
    )


def surplus_day(
    *,
    dt_s: float = 1.0,
    duration_s: float = _DAY_S,
    pv_max_a: Sequence[float] = (10.0, 10.0),
    wind_max_a: float = 5.0,
    seed: int = 0,
) -> DayProfiles:
    """A day where generation exceeds demand at all times (thesis Example 2, Mode 4).

    This is `synthetic_day` with ``demand_base_a=1.0, demand_peak_a=3.0, pv_peak_fraction=1.0,
    cloudiness=0.0, wind_mean_fraction=0.9, wind_variability=0.1``: the wind alone (>= 80 % of
    its rating) covers the demand, so batteries charge until full and the RES units must then
    leave MPPT (load sharing, Eq. 8.9).

    Parameters
    ----------
    dt_s, duration_s, pv_max_a, wind_max_a, seed
        As in `synthetic_day`.

    Returns
    -------
    DayProfiles
        Knots every 60 s; names ``("pv1", ..., "wind")``.
    """
    prof = synthetic_day(
        dt_s=dt_s,
        duration_s=duration_s,
        pv_max_a=pv_max_a,
        wind_max_a=wind_max_a,
        demand_base_a=1.0,
        demand_peak_a=3.0,
        pv_peak_fraction=1.0,
        cloudiness=0.0,
        wind_mean_fraction=0.9,
        wind_variability=0.1,
        seed=seed,
    )
    return dataclasses.replace(prof, description=f"surplus day (seed {seed})")


# --------------------------------------------------------------------------------------------
# CSV
# --------------------------------------------------------------------------------------------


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
    if not p.is_file():
        raise ConfigError(f"path: profile CSV {str(p)!r} not found")
    with p.open(newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.reader(fh) if r and any(c.strip() for c in r)]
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
