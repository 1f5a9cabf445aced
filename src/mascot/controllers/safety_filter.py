"""Reciprocal braking safety filter: every pair of agents stays 2 R_safe apart, Eq. (4.5).

The thesis plans the collision constraint (4.5) inside each follower's NMPC against the other
agents' predictions of the previous sample, and its leader ignores (4.5) (Sec. 4.2). Neither
guarantees (4.5) in closed loop: a prediction can be a sample old, and a follower in front of
a fast leader cannot always get out of the way under the rate bound (4.7). This filter, which
every agent (leader included) applies to its NMPC command, makes (4.5) hold at every sample.

Each agent keeps a *committed box*: the axis-aligned box from its next position to where it
would stop if it braked from then on at the rate bound |Delta u| <= du_max (per axis) of (4.7).
With the single integrator (4.1), braking moves monotonically along each axis, so the whole
braking trajectory lies in that box, and braking one more sample gives a box inside the old
one. The invariant is: every two committed boxes are at least D = 2 R_safe apart.

Each sample, agent i reads the other agents' positions and last inputs (their state messages),
rebuilds everyone's committed box, and for each other agent j takes the separating line of
the two boxes at its closest points, half-way across the gap. It accepts the NMPC command only
if its new committed box stays on its own side of that line by D / 2; otherwise it moves the
command along the segment towards braking (which always qualifies: its box shrinks inside the
old one) by bisection. Agent j does the same with the same line, so the two new boxes are at
least D apart and the invariant holds at the next sample, and so do the positions, which are
corners of the boxes. The command keeps the bounds (4.6) and (4.7): it is a convex combination
of two commands that satisfy them (the NMPC's and braking).

Assumptions: all agents apply the filter with the same du_max and Ts, and each reads the
others' current state exactly (no loss or delay, the ideal transport). A pair that starts
closer than D is only kept from closing in further. The z axis is not filtered: (4.5) is a
planar distance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SafetyFilter", "braking_distance", "committed_boxes"]

# Bisection steps towards braking: the accepted command is within 2^-30 of the boundary.
_BISECTION_STEPS = 30
# Added to D so that round-off in the box arithmetic never lands a pair below D itself.
_ROUNDOFF_M = 1e-9


def braking_distance(u: np.ndarray, *, du_max: float, ts: float) -> np.ndarray:
    """Distance, m, still travelled along each axis after the next sample when braking.

    From velocity input u (..., 2) m/s, braking applies |u| - du_max, |u| - 2 du_max, ... (down
    to 0) on each axis: ts * sum_{m >= 1} max(|u| - m du_max, 0), in closed form.
    """
    a = np.abs(u)
    k = np.floor(a / du_max)
    return ts * (k * a - du_max * k * (k + 1) / 2)


def braking_input(u: np.ndarray, *, du_max: float) -> np.ndarray:
    """The next input when braking from u: each axis |u| - du_max towards 0, m/s."""
    return np.sign(u) * np.maximum(np.abs(u) - du_max, 0.0)


def committed_boxes(
    positions: np.ndarray, inputs: np.ndarray, *, du_max: float, ts: float
) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) corners, (..., 2) m, of the boxes holding each agent's braking trajectory.

    `positions` (..., 2) m are where the agents are after applying `inputs` (..., 2) m/s; the
    box runs from there to the stopping point.
    """
    stop = positions + np.sign(inputs) * braking_distance(inputs, du_max=du_max, ts=ts)
    return np.minimum(positions, stop), np.maximum(positions, stop)


def _separating_lines(lo_i, hi_i, lo_j, hi_j):
    """Unit normal n (M, 2) from each box j to box i at their closest points, their distance
    (M,), and the largest n . x over box j (M,)."""
    gap = np.maximum(lo_i - hi_j, 0.0) - np.maximum(lo_j - hi_i, 0.0)
    dist = np.linalg.norm(gap, axis=1)
    n = gap / np.where(dist > 0, dist, 1.0)[:, None]
    support_j = np.sum(n * np.where(n > 0, hi_j, lo_j), axis=1)
    return n, dist, support_j


@dataclass(frozen=True)
class SafetyFilter:
    """The filter of one agent (see module docstring).

    distance: D = 2 R_safe, m; du_max: rate bound of (4.7), m/s per sample; ts: sample time, s.
    """

    distance: float
    du_max: float
    ts: float

    def filter(
        self,
        position: np.ndarray,
        previous_input: np.ndarray,
        command: np.ndarray,
        others_positions: np.ndarray,
        others_previous_inputs: np.ndarray,
    ) -> tuple[np.ndarray, bool]:
        """The planar command to apply and whether the filter changed it.

        position (2,) m and previous_input (2,) m/s of this agent; command (2,) m/s from its
        NMPC; the other agents' positions (M, 2) m and last inputs (M, 2) m/s.
        """
        if len(others_positions) == 0:
            return command, False
        boxes = committed_boxes(
            np.vstack([position, others_positions]),
            np.vstack([previous_input, others_previous_inputs]),
            du_max=self.du_max,
            ts=self.ts,
        )
        lo, hi = boxes
        n, dist, support_j = _separating_lines(lo[0], hi[0], lo[1:], hi[1:])
        brake = braking_input(previous_input, du_max=self.du_max)
        if np.any(dist <= 0.0):  # overlapping boxes: no separating line, only braking is safe
            return brake, True
        # A pair closer than D (a start inside the distance) may only not close in further.
        d = self.distance + _ROUNDOFF_M
        required = support_j + 0.5 * dist + 0.5 * np.minimum(d, dist)

        def clearance(u: np.ndarray) -> np.ndarray:
            nxt = position + self.ts * u
            lo_u, hi_u = committed_boxes(nxt, u, du_max=self.du_max, ts=self.ts)
            lowest = np.sum(n * np.where(n > 0, lo_u, hi_u), axis=1)  # min of n . x on the box
            return lowest - required

        if np.all(clearance(command) >= 0.0):
            return command, False
        ok, bad = 0.0, 1.0  # fractions of the way from braking to the command
        for _ in range(_BISECTION_STEPS):
            mid = 0.5 * (ok + bad)
            if np.all(clearance(brake + mid * (command - brake)) >= 0.0):
                ok = mid
            else:
                bad = mid
        return brake + ok * (command - brake), True
