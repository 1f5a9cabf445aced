"""The agents of the ch. 7 grid formation.

Each agent is a double integrator (7.1) with the bounded-velocity law (7.27). It knows the
grid (its cell, which neighbours it follows), the rendezvous lines and, for the leader, the
path; the others' states come in messages. A control step takes two exchange rounds:

0. every agent broadcasts its measured state (`StateMsg`); once the mission may have
   started, the leader also broadcasts its reference on the path for the next step
   (`ReferenceMsg`, "shared with the leader's neighbours as soon as it is available");
1. each agent decides: during the rendezvous it follows its own line into its cell; the
   mission starts, for every agent at the same step, once all states it heard say that every
   agent is in its cell and nearly at rest (or the rendezvous has used its time budget); in
   the mission its planar reference comes from its neighbours' states by (7.3)-(7.26) and its
   altitude from the bandwidth it measures (4.19).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mascot.controllers.bounded_velocity import bounded_velocity_control
from mascot.environment.bandwidth import reference_altitude
from mascot.planners.grid_formation import GridLayout, grid_reference
from mascot.planners.paths import ArcLengthPath
from mascot.planners.rendezvous import RendezvousLines
from mascot.runtime.agent import Post, StepOutput
from mascot.runtime.messages import Message
from mascot.runtime.records import ReferenceMsg, StateMsg

__all__ = ["GridAgent", "GridMeasurement", "Rendezvous"]


class GridMeasurement(NamedTuple):
    """An agent's sensors: position (3,) m, velocity (3,) m/s, bandwidth kbit/s."""

    position: np.ndarray
    velocity: np.ndarray
    bandwidth: float


class Rendezvous(NamedTuple):
    """The rendezvous every agent knows: the lines, when the mission may start at the
    earliest (the lines' duration, s), the tolerance m (and m/s) of "in its cell and at rest",
    and the step by which the mission starts anyway."""

    lines: RendezvousLines
    tolerance: float
    budget_steps: int


class GridAgent:
    """Agent `index` of the grid (0: the leader, which needs `path`, `path_speed`, `steps`)."""

    def __init__(
        self,
        index: int,
        layout: GridLayout,
        *,
        ts: float,
        kp: float,
        kd: float,
        m: float,
        gamma: float,
        corner_rule: str,
        tan_half: float,
        b_range: tuple[float, float],
        z_range: tuple[float, float],
        z0: float,
        rendezvous: Rendezvous | None,
        path: ArcLengthPath | None = None,
        path_speed: float = 0.0,
        steps: int = 0,
    ) -> None:
        self.index = index
        self.layout = layout
        self.ts = ts
        self.gains = dict(kp=kp, kd=kd, m=m)
        self.gamma = gamma
        self.corner_rule = corner_rule
        self.tan_half = tan_half
        self.b_range = b_range
        self.z_range = z_range
        self.z0 = z0
        self.rendezvous = rendezvous
        self.h, self.v = int(layout.h[index]), int(layout.v[index])
        if index == 0:
            # The leader's carrot: sigma_k = min(k ts v, L) for mission steps k = 0..steps+1.
            self.sigma = np.minimum(ts * path_speed * np.arange(steps + 2), path.length)
            self.carrots = path.point(self.sigma)
            self.path_length = path.length
            self.start_point = path.start

    def reset(self, seed: int) -> None:
        self.mission_step: int | None = None if self.rendezvous else 0
        self.converged = self.rendezvous is None
        self._states: list[StateMsg | None] = [None] * self.layout.n_agents  # last heard
        self._leader_ref: np.ndarray | None = None
        self._t: float | None = None

    def _may_start(self, k: int) -> bool:
        """Whether the mission may be under way at step k (so the leader's reference counts)."""
        rv = self.rendezvous
        if rv is None or self.mission_step is not None:
            return True
        return k * self.ts >= rv.lines.duration_s or k >= rv.budget_steps

    def _all_in_cells(self) -> bool:
        rv = self.rendezvous
        if any(s is None for s in self._states):
            return False
        pos = np.array([s.position for s in self._states])
        vel = np.array([s.velocity for s in self._states])
        in_cells = np.abs(pos[:, :2] - rv.lines.targets).max() <= rv.tolerance
        return bool(in_cells and np.abs(vel).max() <= rv.tolerance)

    def step(self, t: float, measurement: GridMeasurement, inbox: list[Message]) -> StepOutput:
        k = int(round(t / self.ts))
        me = self.index
        for msg in inbox:
            if type(msg) is StateMsg:
                self._states[msg.sender] = msg
            elif type(msg) is ReferenceMsg:
                self._leader_ref = msg.point
            else:
                raise TypeError(f"agent {me} got an unexpected {type(msg).__name__}")
        if t != self._t:  # round 0: tell the others where I am
            self._t = t
            own = StateMsg(me, k, measurement.position, measurement.velocity)
            self._states[me] = own
            outbox = [Post(own)]
            if me == 0 and self._may_start(k):
                step = self.mission_step or 0
                self._leader_ref = self.carrots[step + 1]
                outbox.append(Post(ReferenceMsg(0, k, self._leader_ref)))
            return StepOutput(None, outbox, {})
        rv = self.rendezvous
        if self.mission_step is None:
            if k >= rv.budget_steps:  # out of time: the mission starts where the swarm is
                self.mission_step = 0
            elif self._may_start(k) and self._all_in_cells():
                self.mission_step, self.converged = 0, True
        step = self.mission_step
        if step is None:
            xy = rv.lines.point((k + 1) * self.ts, me)
            ref = np.array([xy[0], xy[1], self.z0])
        else:
            ref = self._mission_reference(measurement)
            self.mission_step += 1
        u = bounded_velocity_control(measurement.position, measurement.velocity, ref, **self.gains)
        info = {"reference": ref, "mission": step is not None}
        if me == 0:
            info["carrot"] = self.start_point if step is None else self.carrots[step]
            info["mission_step"] = -1 if step is None else step
            info["at_end"] = step is not None and bool(self.sigma[step + 1] >= self.path_length)
            info["converged"] = self.converged
        return StepOutput(u, [], info)

    def _mission_reference(self, m: GridMeasurement) -> np.ndarray:
        def state(j: int):
            if j < 0:
                return None
            s = self._states[j]
            if s is None:
                raise RuntimeError(f"agent {self.index} has never heard its neighbour {j}")
            x, y, z = s.position
            return (x, y, self.tan_half * z)

        d = self.tan_half * m.position[2]
        if self._leader_ref is None and self.index != 0:
            raise RuntimeError(f"agent {self.index} has never heard the leader's reference")
        x, y = grid_reference(
            self.layout,
            self.index,
            d,
            state(self.h),
            state(self.v),
            self._leader_ref,
            gamma=self.gamma,
            corner_rule=self.corner_rule,
        )
        b_min, b_max = self.b_range
        z_min, z_max = self.z_range
        z_ref = reference_altitude(m.bandwidth, b_min=b_min, b_max=b_max, z_min=z_min, z_max=z_max)
        return np.array([x, y, z_ref])
