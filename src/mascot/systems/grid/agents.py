"""The agents of the ch. 7 grid formation.

Each agent is a double integrator (7.1) with the bounded-velocity law (7.27). It knows the
grid (its cell, which neighbours it follows), the rendezvous lines, where every agent takes
off and, for the leader, the path; the others' states come in messages. A control step takes
two exchange rounds (`schedule`):

0. every agent broadcasts its measured state (`StateMsg`); once the mission may have
   started, the leader also broadcasts its reference on the path for the next step
   (`ReferenceMsg`, "shared with the leader's neighbours as soon as it is available");
1. each agent decides: during the rendezvous it follows its own line into its cell; the
   mission starts, for every agent at the same step, once all states it heard say that every
   agent is in its cell and nearly at rest (or the rendezvous has used its time budget); in
   the mission its planar reference comes from its neighbours' states by (7.3)-(7.26) and its
   altitude from the bandwidth it measures (4.19).

An agent decides with whatever has arrived (the newest message of each kind, by stamp):

- a neighbour's state not heard this step: the last one, dead-reckoned at its velocity over
  the steps since (never heard: the neighbour's take-off position, at rest); the reference
  computed from it is then one the neighbour's real position does not give, so the grid's
  overlap gamma is not guaranteed while states are stale;
- the leader's reference not heard this step: the last one (never: the leader's estimated
  position);
- the rendezvous ends only once this agent has heard every agent in its cell at rest (an agent
  never heard keeps it waiting until the time budget); under loss the agents may start the
  mission a few steps apart.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mascot.controllers.bounded_velocity import bounded_velocity_control
from mascot.planners.grid_formation import GridLayout, grid_reference
from mascot.planners.paths import ArcLengthPath
from mascot.planners.rendezvous import RendezvousLines
from mascot.runtime.agent import Post, Schedule, StepContext, StepOutput
from mascot.runtime.messages import Message
from mascot.runtime.records import ReferenceMsg, StateMsg
from mascot.swarm.altitude import AltitudeMap
from mascot.swarm.sensing import Measurement

__all__ = ["GridAgent", "Rendezvous"]

_DECIDE: frozenset = frozenset()
_UNBOUNDED = (np.full(3, -np.inf), np.full(3, np.inf))  # (7.27) bounds the velocity, not u


class Rendezvous(NamedTuple):
    """The rendezvous every agent knows: the lines, when the mission may start at the
    earliest (the lines' duration, s), the tolerance m (and m/s) of "in its cell and at rest",
    and the step by which the mission starts anyway."""

    lines: RendezvousLines
    tolerance: float
    budget_steps: int


class GridAgent:
    """Agent `index` of the grid (0: the leader, which needs `path`, `path_speed`, `steps`).

    start: (N, 3) m, where every agent takes off.
    """

    bounds = _UNBOUNDED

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
        altitude: AltitudeMap,
        z0: float,
        start: np.ndarray,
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
        self.altitude = altitude
        self.z0 = z0
        self.start = np.array(start, dtype=float)
        self.rendezvous = rendezvous
        self.h, self.v = int(layout.h[index]), int(layout.v[index])
        sends = {StateMsg, ReferenceMsg} if index == 0 else {StateMsg}
        self._schedule: Schedule = (frozenset(sends), _DECIDE)
        if index == 0:
            # The leader's carrot: sigma_k = min(k ts v, L) for mission steps k = 0..steps+1.
            self.sigma = np.minimum(ts * path_speed * np.arange(steps + 2), path.length)
            self.carrots = path.point(self.sigma)
            self.path_length = path.length
            self.start_point = path.start

    def reset(self, seed: int) -> None:
        self.mission_step: int | None = None if self.rendezvous else 0
        self.converged = self.rendezvous is None
        n = self.layout.n_agents
        self._pos = self.start.copy()  # every agent's newest state as this one knows it
        self._vel = np.zeros((n, 3))
        self._stamp = np.full(n, -1)
        self._leader_ref: np.ndarray | None = None
        self._ref_stamp = -1

    def schedule(self, k: int) -> Schedule:
        return self._schedule

    def _may_start(self, k: int) -> bool:
        """Whether the mission may be under way at step k (so the leader's reference counts)."""
        rv = self.rendezvous
        if rv is None or self.mission_step is not None:
            return True
        return k * self.ts >= rv.lines.duration_s or k >= rv.budget_steps

    def _all_in_cells(self) -> bool:
        rv = self.rendezvous
        if (self._stamp < 0).any():
            return False
        in_cells = np.abs(self._pos[:, :2] - rv.lines.targets).max() <= rv.tolerance
        return bool(in_cells and np.abs(self._vel).max() <= rv.tolerance)

    def _read(self, inbox: list[Message]) -> None:
        for msg in inbox:
            kind = type(msg)
            if kind is StateMsg:
                j = msg.sender
                if msg.stamp >= self._stamp[j]:
                    self._pos[j], self._vel[j], self._stamp[j] = (
                        msg.position,
                        msg.velocity,
                        msg.stamp,
                    )
            elif kind is ReferenceMsg:
                if msg.stamp >= self._ref_stamp:
                    self._leader_ref, self._ref_stamp = msg.point, msg.stamp
            else:
                raise TypeError(f"agent {self.index} got an unexpected {kind.__name__}")

    def step(self, ctx: StepContext, measurement: Measurement, inbox: list[Message]) -> StepOutput:
        k, me = ctx.k, self.index
        self._read(inbox)
        if ctx.round == 0:  # tell the others where I am
            self._pos[me], self._vel[me], self._stamp[me] = (
                measurement.position, measurement.velocity, k
            )  # fmt: skip
            outbox = [Post(StateMsg(me, k, measurement.position, measurement.velocity))]
            if me == 0 and self._may_start(k):
                step = self.mission_step or 0
                self._leader_ref, self._ref_stamp = self.carrots[step + 1], k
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
            ref = self._mission_reference(k, measurement)
            self.mission_step += 1
        u = bounded_velocity_control(measurement.position, measurement.velocity, ref, **self.gains)
        info = {"reference": ref, "mission": step is not None}
        if me == 0:
            info["carrot"] = self.start_point if step is None else self.carrots[step]
            info["mission_step"] = -1 if step is None else step
            info["at_end"] = step is not None and bool(self.sigma[step + 1] >= self.path_length)
            info["converged"] = self.converged
        return StepOutput(u, [], info)

    def _known(self, j: int, k: int) -> np.ndarray:
        """Agent j's position (3,) m as this one knows it at step k (module docstring)."""
        stamp = self._stamp[j]
        if stamp == k or stamp < 0:
            return self._pos[j]
        return self._pos[j] + (k - stamp) * self.ts * self._vel[j]

    def _mission_reference(self, k: int, m: Measurement) -> np.ndarray:
        def state(j: int):
            if j < 0:
                return None
            x, y, z = self._known(j, k)
            return (x, y, self.tan_half * z)

        d = self.tan_half * m.position[2]
        leader_ref = self._leader_ref if self._leader_ref is not None else self._known(0, k)[:2]
        x, y = grid_reference(
            self.layout,
            self.index,
            d,
            state(self.h),
            state(self.v),
            leader_ref,
            gamma=self.gamma,
            corner_rule=self.corner_rule,
        )
        return np.array([x, y, self.altitude(m.bandwidth)])
