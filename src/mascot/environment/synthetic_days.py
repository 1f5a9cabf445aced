"""Seeded synthetic days for the microgrid (ch. 8): a smooth day like the thesis' Fig. 8.1.2
(Example 1, Modes 1-3) and a day of surplus generation (Example 2, Mode 4)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from mascot.environment.profiles import _DAY_S, DayProfiles, _knot_times, _positive, _pv_ratings
from mascot.errors import ConfigError

__all__ = ["surplus_day", "synthetic_day"]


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
