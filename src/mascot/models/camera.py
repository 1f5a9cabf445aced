"""Downward-looking camera footprint, Eq. (4.8).

The footprint of agent i is the axis-aligned square centred below it with side
L_i = 2 z_i tan(phi/2); R_i = L_i / 2 is its half side (the R_i of Eq. (4.15)).
"""

from __future__ import annotations

import numpy as np
import shapely

__all__ = ["half_side", "footprint_polygons", "swept_footprints"]


def half_side(z: np.ndarray | float, *, aperture_deg: float) -> np.ndarray | float:
    """Half side R = z tan(phi/2) of the square footprint, m (Eq. (4.8) divided by two)."""
    return z * np.tan(np.deg2rad(aperture_deg) / 2.0)


def footprint_polygons(positions: np.ndarray, *, aperture_deg: float) -> np.ndarray:
    """Square footprints of agents at positions (..., 3) m, as a shapely array of shape (...)."""
    p = np.asarray(positions, dtype=float)
    r = half_side(p[..., 2], aperture_deg=aperture_deg)
    return shapely.box(p[..., 0] - r, p[..., 1] - r, p[..., 0] + r, p[..., 1] + r)


def swept_footprints(positions: np.ndarray, *, aperture_deg: float) -> np.ndarray:
    """Ground area swept by each footprint during each sample, shapely array (T, N).

    Between two samples the single integrator (4.1) moves the centre and the altitude linearly,
    so the footprint is (1-t) A + t B for the squares A, B at the two samples. For convex A, B
    the union of those sets over t in [0, 1] is exactly conv(A u B), so the union of these hulls
    is the exact covered area of the simulated motion, not a sampled approximation.

    Parameters
    ----------
    positions : (T+1, N, 3) m
    """
    p = np.asarray(positions, dtype=float)
    r = half_side(p[..., 2], aperture_deg=aperture_deg)
    corners = np.stack(
        [
            np.stack([p[..., 0] - r, p[..., 1] - r], axis=-1),
            np.stack([p[..., 0] + r, p[..., 1] - r], axis=-1),
            np.stack([p[..., 0] + r, p[..., 1] + r], axis=-1),
            np.stack([p[..., 0] - r, p[..., 1] + r], axis=-1),
        ],
        axis=-2,
    )  # (T+1, N, 4, 2)
    pairs = np.concatenate([corners[:-1], corners[1:]], axis=-2)  # (T, N, 8, 2)
    return shapely.convex_hull(shapely.multipoints(pairs))
