"""Rendezvous into an admissible grid (beyond the thesis: Sec. 7.4 leaves it as future work).

Agents scattered at random are assigned to the grid's cells by the assignment problem on squared
distances (discrete optimal transport, `scipy.optimize.linear_sum_assignment`) and then follow
straight lines to their cells, all parametrised by the same s(t) in [0, 1].

Why this keeps them apart: an optimal assignment for the squared-distance cost is cyclically
monotone, so for any two agents with starts a_i, a_j and cells b_i, b_j,
(a_i - a_j) . (b_i - b_j) >= 0. On synchronised straight lines their separation is then

    |(1 - s)(a_i - a_j) + s (b_i - b_j)|^2 >= (1 - s)^2 |a_i - a_j|^2 + s^2 |b_i - b_j|^2
                                          >= min(|a_i - a_j|, |b_i - b_j|)^2 / 2,

so agents that start at least D apart, going to cells at least D apart, never come closer than
D / sqrt(2) (`guaranteed_separation`). The bounded controller (7.27) tracks a slowly moving
reference with a lag proportional to its speed, the same for every agent, so the real
trajectories are delayed copies of these lines; the simulated minimum distance is reported and
tested.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from mascot.errors import ConfigError

__all__ = ["RendezvousLines", "assign_cells", "guaranteed_separation", "random_start"]


def random_start(
    rng: np.random.Generator,
    centre: np.ndarray,
    n_agents: int,
    *,
    box_m: float,
    min_separation_m: float,
    key: str = "grid.start_box_m",
    tries: int = 20000,
) -> np.ndarray:
    """(N, 2) m, points uniform in the square of side `box_m` around `centre`, pairwise at
    least `min_separation_m` apart (sequential rejection sampling)."""
    points: list[np.ndarray] = []
    for _ in range(tries):
        p = np.asarray(centre, dtype=float) + rng.uniform(-box_m / 2, box_m / 2, size=2)
        if all(np.linalg.norm(p - q) >= min_separation_m for q in points):
            points.append(p)
            if len(points) == n_agents:
                return np.array(points)
    raise ConfigError(
        f"{key}: a {box_m} m box cannot hold {n_agents} agents {min_separation_m} m apart; "
        "enlarge it or lower grid.start_min_separation_m"
    )


def assign_cells(starts: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Index of the start point sent to each cell: `starts[order[c]]` goes to `cells[c]`.

    Minimises the total squared distance (linear_sum_assignment on the (N, N) cost).
    """
    cost = np.sum((np.asarray(starts)[:, None, :] - np.asarray(cells)[None, :, :]) ** 2, axis=-1)
    rows, cols = linear_sum_assignment(cost)
    order = np.empty(len(cols), dtype=int)
    order[cols] = rows
    return order


def guaranteed_separation(starts: np.ndarray, targets: np.ndarray) -> float:
    """Lower bound min(D_start, D_cells) / sqrt(2) on the separation along synchronised lines."""

    def closest(p: np.ndarray) -> float:
        d = np.linalg.norm(p[:, None] - p[None, :], axis=-1)
        return float(d[np.triu_indices(len(p), 1)].min()) if len(p) > 1 else np.inf

    return min(closest(np.asarray(starts)), closest(np.asarray(targets))) / np.sqrt(2.0)


@dataclass(frozen=True)
class RendezvousLines:
    """The synchronised straight lines from the starts (N, 2) m to the cells (N, 2) m: every
    agent's reference is at the same fraction s = t / T of its line, with T making the longest
    line's reference move at `speed_mps`. Each agent follows its own row."""

    starts: np.ndarray
    targets: np.ndarray
    speed_mps: float

    @property
    def longest_m(self) -> float:
        return float(np.linalg.norm(self.targets - self.starts, axis=1).max())

    @property
    def duration_s(self) -> float:
        """T, s: when every reference has reached its cell."""
        return self.longest_m / self.speed_mps

    def point(self, t: float, agent: int | slice = slice(None)) -> np.ndarray:
        """(2,) m for one agent (or (N, 2) for all): its reference at time t s."""
        longest = self.longest_m
        s = 1.0 if longest == 0 else min(t * self.speed_mps / longest, 1.0)
        start = self.starts[agent]
        return start + s * (self.targets[agent] - start)
