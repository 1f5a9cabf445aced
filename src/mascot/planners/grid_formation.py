"""Grid formations of thesis ch. 7: admissible configurations (Definition 1) and the
decentralised reference rules (7.3)-(7.26).

Cells are (row, col) around the leader at (0, 0): rows grow upwards, columns to the right, so
(i, j) with i, j > 0 is the top-right quadrant (Fig. 7.2.1).

Rules of Sec. 7.2 as implemented (`check_admissible`):

1. axis cells (0, j), (0, -q), (i, 0), (-p, 0): the thesis adds them "freely"; we require the
   inner neighbour on the axis ((0, 2) needs (0, 1)), since each agent's reference is computed
   from its neighbours and a gap on an axis would be a hole in the coverage;
2. (i, j), i, j > 0 needs (i - 1, j) and (i, j - 1);
3. (i, -q), i, q > 0 needs (i - 1, -q) and (i, -q + 1);
4. (-p, -q), p, q > 0 needs (-p + 1, -q) and (-p, -q + 1);
5. (-p, j), p, j > 0 needs (-p + 1, j) and (-p, j - 1). The thesis prints (-p, j + 1), the
   neighbour *away* from the axis, which breaks the symmetry of rules 2-4 and would make every
   bottom-right cell depend on one further out; we read it as a typo.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numba import njit

from mascot.errors import ConfigError

__all__ = [
    "GridLayout",
    "check_admissible",
    "formation_offsets",
    "grid_reference",
    "reference_from",
    "required_neighbours",
]

Cell = tuple[int, int]


def _sign(x: int) -> int:
    return (x > 0) - (x < 0)


def required_neighbours(cell: Cell) -> tuple[int, tuple[Cell, ...]]:
    """(rule number, cells that must be present) for `cell` to be added (Definition 1)."""
    i, j = cell
    si, sj = _sign(i), _sign(j)
    if (i, j) == (0, 0):
        return 0, ()
    if i == 0 or j == 0:  # rule 1: the inner neighbour on the axis
        return 1, ((i - si, j - sj),)
    rule = {(1, 1): 2, (1, -1): 3, (-1, -1): 4, (-1, 1): 5}[(si, sj)]
    return rule, ((i - si, j), (i, j - sj))  # the neighbours towards both axes


def check_admissible(cells: Iterable[Iterable[int]], *, key: str = "grid.cells") -> list[Cell]:
    """Validate a grid configuration; return its cells as tuples, leader first.

    Raises ConfigError naming the first cell that breaks a rule and the neighbour it misses.
    """
    listed = [tuple(int(v) for v in c) for c in cells]
    if any(len(c) != 2 for c in listed):
        raise ConfigError(f"{key}: each cell is a [row, col] pair of integers")
    seen: set[Cell] = set()
    for c in listed:
        if c in seen:
            raise ConfigError(f"{key}: cell {c} is listed twice")
        seen.add(c)
    if (0, 0) not in seen:
        raise ConfigError(f"{key}: the leader's cell (0, 0) is missing")
    for c in sorted(seen, key=lambda c: (abs(c[0]) + abs(c[1]), c)):
        rule, needs = required_neighbours(c)
        missing = [n for n in needs if n not in seen]
        if missing:
            raise ConfigError(
                f"{key}: cell {c} needs {' and '.join(map(str, needs))} (rule {rule} of "
                f"Definition 1); missing {', '.join(map(str, missing))}"
            )
    return [(0, 0)] + [c for c in listed if c != (0, 0)]


@dataclass(frozen=True)
class GridLayout:
    """An admissible grid as index arrays, leader first (agent 0 is cell (0, 0)).

    Attributes
    ----------
    cells : (N, 2) int, (row, col) of each agent
    h : (N,) int, the neighbour towards the vertical axis, (row, col - sign(col)); -1 if none
    v : (N,) int, the neighbour towards the horizontal axis, (row - sign(row), col); -1 if none
    sx, sy : (N,) float, sign(col) and sign(row): the quadrant, +-1, or 0 on an axis
    """

    cells: np.ndarray
    h: np.ndarray
    v: np.ndarray
    sx: np.ndarray
    sy: np.ndarray

    @classmethod
    def from_cells(cls, cells: Iterable[Iterable[int]], *, key: str = "grid.cells") -> GridLayout:
        """Validate (Definition 1) and index a configuration; raises ConfigError if invalid."""
        ordered = check_admissible(cells, key=key)
        index = {c: k for k, c in enumerate(ordered)}
        arr = np.array(ordered, dtype=int)
        sy, sx = np.sign(arr[:, 0]), np.sign(arr[:, 1])
        h = [index[(r, c - s)] if s else -1 for (r, c), s in zip(ordered, sx, strict=True)]
        v = [index[(r - s, c)] if s else -1 for (r, c), s in zip(ordered, sy, strict=True)]
        return cls(arr, np.array(h), np.array(v), sx.astype(float), sy.astype(float))

    @property
    def n_agents(self) -> int:
        return len(self.cells)


def grid_reference(
    layout: GridLayout,
    agent: int,
    d: float,
    h: tuple[float, float, float] | None,
    v: tuple[float, float, float] | None,
    leader_ref: tuple[float, float],
    *,
    gamma: float,
    corner_rule: str = "blend",
) -> tuple[float, float]:
    """Planar reference of one agent from its neighbours' current state, Eqs. (7.3)-(7.26).

    A follower uses only its (at most two) neighbours towards the axes and, on an axis, the
    leader's broadcast reference; every agent evaluates it at the same sample from the states
    its neighbours sent (a Jacobi step: no agent waits for another's new reference).

    The eight quadrant equations are one rule written in mirrored coordinates X = sx x,
    Y = sy y, in which every quadrant looks like the first one (7.11)-(7.14): the agent's inner
    corner (lower-left in quadrant 1) goes to

        X_corner = f(X_h + d_h, X_v - d_v),   Y_corner = f(Y_h - d_h, Y_v + d_v),

    with f = min when the two neighbours' squares do not overlap (Fig. 7.2.2(a)-(c): a gap
    between them must be closed by this agent) and f = max when they overlap (Fig. 7.2.2(d):
    the tight corner), and the centre is the corner plus d - gamma on each axis. Mirrored back,
    this is (7.11)-(7.19), (7.21) as printed. The bottom-half equations have typos we correct:
    (7.20), (7.22), (7.24), (7.26) print the upper half's y edges (y_h - d_h, y_v + d_v), but
    below the axis the neighbour v is above the agent, so the edges facing it are y_h + d_h and
    y_v - d_v (taken literally, the agent would aim at v's far edge); (7.23), (7.25) swap the x
    edges the same way; and (7.20), (7.22) add d_(-p+1,-q) where the agent's own half side is
    subtracted. Axis agents follow (7.3)-(7.10).

    `corner_rule="thesis"` switches f abruptly when the neighbours stop overlapping; the corner
    agent then has to cover the jump at speed < M while the gap is already open, which leaves
    small holes. `"blend"` (the default, beyond the thesis) slides continuously between the
    two: f = w max + (1 - w) min with w = clip(depth / gamma, 0, 1), where depth is how far the
    neighbours' squares overlap (the smaller of the two axes). At rest depth = gamma, so the
    grid is the thesis' one; as the neighbours separate the corner agent is already moving in.

    Parameters
    ----------
    layout : the grid; `agent` its row (0 the leader, whose reference is `leader_ref`)
    d : m, the agent's own half side d = tan(phi/2) z, Eq. (7.2)
    h, v : (x, y, d) m of the neighbours towards the vertical / horizontal axis (None where
        `layout.h` / `layout.v` has none)
    leader_ref : (2,) m, the leader's reference point on the path at the next step
    gamma : m >= 0, the desired overlap (0: squares just touch)
    corner_rule : "blend" or "thesis"

    Returns
    -------
    (x^r, y^r) m, as a tuple of floats.
    """
    if agent == 0:
        return float(leader_ref[0]), float(leader_ref[1])
    sx, sy = float(layout.sx[agent]), float(layout.sy[agent])
    hx, hy, dh = h if sx != 0 else (0.0, 0.0, 0.0)
    vx, vy, dv = v if sy != 0 else (0.0, 0.0, 0.0)
    return reference_from(
        sx, sy, d, hx, hy, dh, vx, vy, dv, float(leader_ref[0]), float(leader_ref[1]),
        gamma, corner_rule == "thesis",
    )  # fmt: skip


@njit(cache=True)
def reference_from(sx, sy, d, hx, hy, dh, vx, vy, dv, lx, ly, gamma, thesis):  # pragma: no cover
    """`grid_reference` of a follower on plain numbers, compiled (every agent calls it at every
    control step): its quadrant signs sx, sy (+-1, or 0 on an axis), its half side d, the
    neighbours' (x, y, half side) towards the vertical (h) and horizontal (v) axis (ignored
    where the sign is 0), the leader's reference (lx, ly) m, gamma m, and whether the corner
    rule is the thesis' abrupt one. Returns (x^r, y^r) m."""
    step = d - gamma
    # Mirrored neighbour coordinates: every quadrant reads like the first.
    hx, hy = hx * sx, hy * sy
    vx, vy = vx * sx, vy * sy
    if sx != 0 and sy != 0:
        depth = min(dh + dv - abs(hx - vx), dh + dv - abs(hy - vy))
        if thesis or gamma == 0:
            w = 1.0 if depth > 0 else 0.0
        else:
            w = min(max(depth, 0.0), gamma) / gamma  # clip first: no overflow for a tiny gamma
        ax, bx, ay, by = hx + dh, vx - dv, hy - dh, vy + dv
        cx = w * max(ax, bx) + (1 - w) * min(ax, bx)
        cy = w * max(ay, by) + (1 - w) * min(ay, by)
        return sx * (cx + step), sy * (cy + step)
    # Axis agents, (7.3)-(7.10): one neighbour, the other coordinate is the leader's.
    if sx != 0:
        return sx * (hx + dh + step), ly
    return lx, sy * (vy + dv + step)


def formation_offsets(layout: GridLayout, *, half_side: float, gamma: float) -> np.ndarray:
    """(N, 2) m, positions relative to the leader of the grid at rest with equal half sides.

    Cell (row, col) sits at (2d - gamma) (col, row): the fixed point of `grid_reference`
    when every footprint has half side d. Used for the start of a mission and the rendezvous.
    """
    pitch = 2.0 * half_side - gamma
    return pitch * layout.cells[:, ::-1].astype(float)
