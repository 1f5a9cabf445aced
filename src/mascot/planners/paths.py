"""Predefined leader paths of thesis ch. 4 (sine-, semicircle- and road-like), by arc length.

The thesis only names the shapes (Sec. 4.6); their sizes here are scenario keys, chosen so a
mission at the leader's 0.7 m/s lasts a few hundred seconds as in the thesis. Each shape is a
parametric curve sampled densely and re-parametrised by arc length, so the leader's reference
advances at a constant speed along it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ArcLengthPath", "road_path", "semicircle_path", "sine_path"]

_SAMPLES = 4001  # dense enough that the chord error is far below a centimetre


@dataclass(frozen=True)
class ArcLengthPath:
    """A planar curve given by dense samples `xy` (M, 2) m, evaluated by arc length s in m."""

    xy: np.ndarray

    def __post_init__(self) -> None:
        seg = np.linalg.norm(np.diff(self.xy, axis=0), axis=1)
        object.__setattr__(self, "_s", np.concatenate([[0.0], np.cumsum(seg)]))

    @property
    def length(self) -> float:
        """Total arc length, m."""
        return float(self._s[-1])

    def point(self, s: np.ndarray | float) -> np.ndarray:
        """Points at arc length s (clipped to [0, length]), shape (..., 2) m."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        return np.stack(
            [np.interp(s, self._s, self.xy[:, 0]), np.interp(s, self._s, self.xy[:, 1])], -1
        )

    @property
    def start(self) -> np.ndarray:
        return self.xy[0].copy()

    @property
    def end(self) -> np.ndarray:
        return self.xy[-1].copy()

    def heading(self, s: float) -> np.ndarray:
        """Unit tangent at arc length s."""
        ds = min(0.5, self.length / 100)
        d = self.point(min(s + ds, self.length)) - self.point(max(s - ds, 0.0))
        return d / np.linalg.norm(d)


def sine_path(
    *, x_start: float, x_end: float, y_center: float, amplitude: float, periods: float
) -> ArcLengthPath:
    """y = y_c + A sin(2 pi periods (x - x_start) / (x_end - x_start)), x from x_start to x_end."""
    x = np.linspace(x_start, x_end, _SAMPLES)
    y = y_center + amplitude * np.sin(2 * np.pi * periods * (x - x_start) / (x_end - x_start))
    return ArcLengthPath(np.column_stack([x, y]))


def semicircle_path(*, center_x: float, center_y: float, radius: float) -> ArcLengthPath:
    """Upper half circle of `radius` about the centre, travelled from its left end to its right."""
    th = np.linspace(np.pi, 0.0, _SAMPLES)
    return ArcLengthPath(
        np.column_stack([center_x + radius * np.cos(th), center_y + radius * np.sin(th)])
    )


def road_path(*, waypoints: np.ndarray, corner_radius: float) -> ArcLengthPath:
    """A road: straight segments between waypoints (K, 2) m with rounded corners.

    Each interior corner is replaced by a quadratic Bezier curve from a point `corner_radius`
    before it to a point `corner_radius` after it (at most half of each adjacent segment), with
    the corner as control point: tangent-continuous, like a road's bends.
    """
    wp = np.asarray(waypoints, dtype=float)
    pieces = [wp[:1]]
    for k in range(1, len(wp) - 1):
        a, p, b = wp[k - 1], wp[k], wp[k + 1]
        d = min(corner_radius, np.linalg.norm(p - a) / 2, np.linalg.norm(b - p) / 2)
        p_in = p + d * (a - p) / np.linalg.norm(a - p)
        p_out = p + d * (b - p) / np.linalg.norm(b - p)
        t = np.linspace(0.0, 1.0, 200)[:, None]
        bezier = (1 - t) ** 2 * p_in + 2 * (1 - t) * t * p + t**2 * p_out
        pieces += [_segment(pieces[-1][-1], p_in), bezier]
    pieces.append(_segment(pieces[-1][-1], wp[-1]))
    xy = np.concatenate(pieces)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(xy, axis=0), axis=1) > 1e-9])
    return ArcLengthPath(xy[keep])


def _segment(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    n = max(2, int(np.linalg.norm(b - a) / 0.05))
    return np.linspace(a, b, n)
