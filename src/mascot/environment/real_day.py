"""A measured day for the microgrid (ch. 8): TMY3 sun and wind (pvlib) and a VDI 4655
household (demandlib), both from data that installs with PyPI packages.

PV and wind come from pvlib's TMY3 file ``723170TYA.CSV`` (Greensboro Piedmont Triad Intl.,
NC, USA; local standard time UTC-5, no daylight saving). The household demand is the VDI 4655
one-minute typical day of demandlib. Knots are 1 minute apart. pvlib, pandas and demandlib are
imported lazily, so the rest of mascot works without them.
"""

from __future__ import annotations

import datetime
import functools
import importlib
import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from mascot.environment.profiles import (
    _DAY_S,
    _KNOT_DT_S,
    V_BUS_NOM,
    DayProfiles,
    _knot_times,
    _positive,
    _pv_ratings,
    _readonly,
)
from mascot.errors import ConfigError

__all__ = ["real_day", "wind_power_fraction"]

_YEAR_S = 365 * _DAY_S
_TMY_FILE = "723170TYA.CSV"
_TMY_YEAR = 2001
# DWD test-reference-year region whose VDI 4655 energy factors are used (4 = Potsdam).
_VDI_TRY_REGION = 4
_VDI_HOUSES = {
    "EFH": {"N_Pers": 3, "N_WE": 1, "Q_Heiz_a": 6000.0, "Q_TWW_a": 1500.0, "W_a": 5250.0},
    "MFH": {"N_Pers": 30, "N_WE": 10, "Q_Heiz_a": 60000.0, "Q_TWW_a": 15000.0, "W_a": 35000.0},
}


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
