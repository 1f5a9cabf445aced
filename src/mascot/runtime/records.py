"""The message types the swarms exchange (registered type ids in brackets).

Like a middleware's standard messages, they are shared by every system: a new system reuses
them or registers its own next to its agents.
"""

from __future__ import annotations

import numpy as np

from mascot.runtime.messages import Message, array, message

__all__ = ["PlanMsg", "ReferenceMsg", "RiskMsg", "StateMsg", "SwarmStateMsg", "TrajectoryMsg"]


@message(1)
class StateMsg(Message):
    """An agent's measured state: position (3,) m and velocity (3,) m/s (for a single
    integrator, the input it applied over the last sample)."""

    position: np.ndarray = array(3)
    velocity: np.ndarray = array(3)


@message(2)
class PlanMsg(Message):
    """The positions (K, 3) m an agent plans for itself: row r is where it plans to be at
    sample `stamp` + r (a plan made at the previous sample, so row 0 is its expected position
    now)."""

    positions: np.ndarray = array(None, 3)


@message(3)
class RiskMsg(Message):
    """A follower's risk of detachment: its worst footprint-distance ratio rho over the
    actuation-graph neighbours it heard from (Sec. 4.3; 1 = the squares stop overlapping)."""

    ratio: float


@message(4)
class SwarmStateMsg(Message):
    """The leader's decision for this sample: tracking (False) or recovery (True), Sec. 4.3."""

    recovery: bool


@message(5)
class ReferenceMsg(Message):
    """The leader's planar reference point (2,) m for the next sample (ch. 7: the axis agents
    take their other coordinate from it)."""

    point: np.ndarray = array(2)


@message(6)
class TrajectoryMsg(Message):
    """An agent's planned trajectory x(k+1|k) .. x(k+H_P|k), (H_P, 6): position m, velocity
    m/s per row, planned at step k = `stamp` (the broadcast of Eq. (6.13); 6 x H_P floats)."""

    states: np.ndarray = array(None, 6)
