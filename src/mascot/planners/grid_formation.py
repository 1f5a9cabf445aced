"""Grid formations of thesis ch. 7: admissible configurations (Definition 1).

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

from mascot.errors import ConfigError

__all__ = ["check_admissible", "required_neighbours"]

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
