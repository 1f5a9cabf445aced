"""Shape of the swarm's instantaneous coverage: gaps (detachments) and circularity (7.39).

Both take the agents' positions (T, N, 3) and the camera aperture, so they apply to any swarm
(the ch. 7 grid and the ch. 4 NMPC alike, for the comparison of Sec. 7.4.3).
"""

from __future__ import annotations

import numpy as np
import shapely
from scipy import ndimage

from mascot.models.camera import footprint_polygons, half_side

__all__ = [
    "circularity",
    "coverage_gaps",
    "detachment_ratios",
    "mission_samples",
    "sample_indices",
]

_CHUNK = 2048  # samples per block of the gap test, bounds its memory to a few tens of MB
# Connectivity inside one time slice only: the 3D labelling must not join consecutive samples.
_FOUR = np.zeros((3, 3, 3), bool)
_FOUR[1] = ndimage.generate_binary_structure(2, 1)
_EIGHT = np.zeros((3, 3, 3), bool)
_EIGHT[1] = True


def _components_per_slice(mask: np.ndarray, structure: np.ndarray) -> np.ndarray:
    labels, count = ndimage.label(mask, structure=structure)
    if count == 0:
        return np.zeros(len(mask), int)
    first_t = np.array([s[0].start for s in ndimage.find_objects(labels)])
    return np.bincount(first_t, minlength=len(mask))


def _cell_centres(c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(t, 2N-1) midpoints between the sorted square edges c -+ d along one axis."""
    e = np.sort(np.concatenate([c - d, c + d], axis=1), axis=1)
    return 0.5 * (e[:, 1:] + e[:, :-1])


def coverage_gaps(positions: np.ndarray, *, aperture_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Per sample: (footprints' union not connected, union has a hole); two (T,) bool arrays.

    Exact for axis-aligned squares: the squares' edges cut the plane into a (2N-1)^2 grid of
    cells, each covered wholly or not at all by each square, so the union's topology is that
    of the covered cells. Covered cells are joined through shared sides (squares that only
    touch, or meet at a corner, count as detached: no area in common to stitch frames over);
    the uncovered ones through sides and corners, and any uncovered component that does not
    reach the border is a hole inside the grid's hull.
    """
    p = np.asarray(positions, dtype=float)
    r = half_side(p[..., 2], aperture_deg=aperture_deg)
    disconnected, holes = [], []
    for lo in range(0, len(p), _CHUNK):
        x, y, d = p[lo : lo + _CHUNK, :, 0], p[lo : lo + _CHUNK, :, 1], r[lo : lo + _CHUNK]

        mx, my = _cell_centres(x, d), _cell_centres(y, d)
        in_x = np.abs(mx[:, None, :] - x[:, :, None]) < d[:, :, None]  # (t, N, 2N-1)
        in_y = np.abs(my[:, None, :] - y[:, :, None]) < d[:, :, None]
        covered = np.einsum("tny,tnx->tyx", in_y.astype(np.uint8), in_x.astype(np.uint8)) > 0
        covered = np.pad(covered, ((0, 0), (1, 1), (1, 1)))  # an uncovered border ring
        disconnected.append(_components_per_slice(covered, _FOUR) > 1)
        holes.append(_components_per_slice(~covered, _EIGHT) > 1)
    return np.concatenate(disconnected), np.concatenate(holes)


def circularity(positions: np.ndarray, *, aperture_deg: float) -> np.ndarray:
    """Circularity parameter CP(t), Eq. (7.39), per sample; (T,) in (0, 1].

    CP = min / max distance from the leader (agent 0) to the boundary E(t) of the union of the
    footprints at t. The boundary is every ring of the union (holes and detached parts
    included, so a gap lowers CP); the farthest boundary point of a polygon is one of its
    vertices, so the max is taken over them.
    """
    p = np.asarray(positions, dtype=float)
    boundary = shapely.boundary(
        shapely.union_all(footprint_polygons(p, aperture_deg=aperture_deg), axis=1)
    )
    leader = shapely.points(p[:, 0, 0], p[:, 0, 1])
    nearest = shapely.distance(leader, boundary)
    coords, owner = shapely.get_coordinates(boundary, return_index=True)
    far = np.zeros(len(p))
    np.maximum.at(far, owner, np.linalg.norm(coords - p[owner, 0, :2], axis=1))
    return nearest / far


def sample_indices(n_samples: int, every: int) -> np.ndarray:
    """0, every, 2 every, ... and always the last sample."""
    idx = np.arange(0, n_samples, max(every, 1))
    return idx if idx[-1] == n_samples - 1 else np.append(idx, n_samples - 1)


def mission_samples(result, sample_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(mission time s, positions (T, N, 3) m) of a swarm result about every `sample_s`.

    The mission starts at `result.mission_start` (after a grid rendezvous; 0 for ch. 4), and
    the last sample is always included.
    """
    k0 = getattr(result, "mission_start", 0)
    idx = k0 + sample_indices(len(result.time) - k0, int(round(sample_s / result.ts_s)))
    return result.time[idx] - result.time[k0], result.positions[idx]


def detachment_ratios(positions: np.ndarray, edges: np.ndarray, tan_half: float) -> np.ndarray:
    """rho_ij = ||X_i - X_j||_inf / (R_i + R_j) for each actuation edge (E, 2); shape (..., E).

    rho = 1 when the two square footprints (4.8) just stop overlapping, rho = r (the overlap
    ratio of (4.15)) at the followers' target distance. The followers' risk of detachment
    (Sec. 4.3) and the `detached_time_s` metric are both this ratio.
    """
    p = np.asarray(positions)
    a, b = p[..., edges[:, 0], :], p[..., edges[:, 1], :]
    gap = np.max(np.abs(a[..., :2] - b[..., :2]), axis=-1)
    return gap / (tan_half * (a[..., 2] + b[..., 2]))
