"""The agents of the ch. 7 grid formation.

Each agent is a double integrator (7.1) with the bounded-velocity law (7.27). It knows the
grid (its cell, which neighbours it follows), the rendezvous lines, where every agent takes
off and, for the leader, the path; the others' states come in messages. A control step takes
two exchange rounds (`schedule`):

0. every agent sends its measured state (`StateMsg`): to everyone during the rendezvous
   (whose end every agent decides from all states), to the agents that take their reference
   from it in the mission (those whose neighbour towards an axis it is); once the mission may
   have started, the leader also sends its reference on the path for the next step to the
   agents on the axes, which take their other coordinate from it (`ReferenceMsg`, "shared
   with the leader's neighbours as soon as it is available");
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
from numba import njit

from mascot.controllers.bounded_velocity import bounded_velocity_control_3, bounded_velocity_law
from mascot.planners.grid_formation import GridLayout, reference_from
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
_NOWHERE = np.zeros(3)  # the neighbour an agent on an axis does not have (never read)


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
        self.gains = (kp, kd, m)
        self.gamma = gamma
        self.corner_rule = corner_rule
        self._thesis_rule = corner_rule == "thesis"
        self.tan_half = tan_half
        self.altitude = altitude
        self.z0 = z0
        self.start = np.array(start, dtype=float)
        self.rendezvous = rendezvous
        self.h, self.v = int(layout.h[index]), int(layout.v[index])
        self._sx, self._sy = float(layout.sx[index]), float(layout.sy[index])
        # Who reads this agent's state in the mission, and (leader) its reference.
        reads_me = (layout.h == index) | (layout.v == index)
        self._dependents = tuple(int(j) for j in np.flatnonzero(reads_me))
        on_axis = (layout.sx == 0) | (layout.sy == 0)
        self._axis_agents = tuple(int(j) for j in np.flatnonzero(on_axis) if j != 0)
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
        # Every agent's newest state as this one knows it (None: never heard).
        self._states: list[StateMsg | None] = [None] * self.layout.n_agents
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
        if any(s is None for s in self._states):
            return False
        pos = np.array([s.position for s in self._states])
        vel = np.array([s.velocity for s in self._states])
        in_cells = np.abs(pos[:, :2] - rv.lines.targets).max() <= rv.tolerance
        return bool(in_cells and np.abs(vel).max() <= rv.tolerance)

    def _read(self, inbox: list[Message]) -> None:
        states = self._states
        for msg in inbox:
            kind = type(msg)
            if kind is StateMsg:
                known = states[msg.sender]
                if known is None or msg.stamp >= known.stamp:
                    states[msg.sender] = msg
            elif kind is ReferenceMsg:
                if msg.stamp >= self._ref_stamp:
                    self._leader_ref, self._ref_stamp = msg.point, msg.stamp
            else:
                raise TypeError(f"agent {self.index} got an unexpected {kind.__name__}")

    def step(self, ctx: StepContext, measurement: Measurement, inbox: list[Message]) -> StepOutput:
        k, me = ctx.k, self.index
        if inbox:
            self._read(inbox)
        if ctx.round == 0:  # tell the others where I am
            own = StateMsg(me, k, measurement.position, measurement.velocity)
            self._states[me] = own
            outbox = [Post(own, None if self.mission_step is None else self._dependents)]
            if me == 0 and self._may_start(k):
                step = self.mission_step or 0
                self._leader_ref, self._ref_stamp = self.carrots[step + 1], k
                outbox.append(Post(ReferenceMsg(0, k, self._leader_ref), self._axis_agents))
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
            u = bounded_velocity_control_3(
                measurement.position, measurement.velocity, ref, *self.gains
            )
        else:
            u, ref = self._mission_command(k, measurement)
            self.mission_step += 1
        info = {"reference": ref, "mission": step is not None}
        if me == 0:
            info["carrot"] = self.start_point if step is None else self.carrots[step]
            info["mission_step"] = -1 if step is None else step
            info["at_end"] = step is not None and bool(self.sigma[step + 1] >= self.path_length)
            info["converged"] = self.converged
        return StepOutput(u, [], info)

    def _known(self, j: int, k: int) -> np.ndarray:
        """Agent j's position (3,) m as this one knows it at step k (module docstring)."""
        s = self._states[j]
        if s is None:
            return self.start[j]
        if s.stamp == k:
            return s.position
        return s.position + (k - s.stamp) * self.ts * s.velocity

    def _mission_command(self, k: int, m: Measurement) -> tuple[np.ndarray, np.ndarray]:
        """(u, reference): the command (7.27) towards (x^r, y^r) of (7.3)-(7.26) from the
        neighbours as this agent knows them, at the altitude (4.19) of the bandwidth it
        measures."""
        z_ref = self.altitude(m.bandwidth)
        if self.index == 0:
            ref = np.array([self._leader_ref[0], self._leader_ref[1], z_ref])
            return bounded_velocity_control_3(m.position, m.velocity, ref, *self.gains), ref
        has_h, has_v = self.h >= 0, self.v >= 0
        out = np.empty(6)  # fresh each step: the trace keeps the reference
        _follower_command(
            m.position, m.velocity, z_ref, self._sx, self._sy, self.tan_half,
            self._known(self.h, k) if has_h else _NOWHERE, has_h,
            self._known(self.v, k) if has_v else _NOWHERE, has_v,
            self._known(0, k) if self._leader_ref is None else self._leader_ref,
            self.gamma, self._thesis_rule, *self.gains, out,
        )  # fmt: skip
        return out[:3], out[3:]


@njit(cache=True)
def _follower_command(pos, vel, z_ref, sx, sy, th, h, has_h, v, has_v, lead, gamma, thesis, kp, kd, m, out):  # fmt: skip  # noqa: E501  # pragma: no cover (compiled)
    """A follower's decision, compiled (every follower takes it at every control step): its
    reference from the neighbours' positions h, v (3,) m towards the vertical / horizontal axis
    (`planners.grid_formation.reference_from`; half sides tan(phi/2) z, (7.2)) and the leader's
    reference `lead`, at altitude z_ref, and the command (7.27) towards it: out[:3] = u,
    out[3:] = the reference (written in place: returning arrays costs numba more than this)."""
    hx = hy = dh = vx = vy = dv = 0.0
    if has_h:
        hx, hy, dh = h[0], h[1], th * h[2]
    if has_v:
        vx, vy, dv = v[0], v[1], th * v[2]
    x, y = reference_from(
        sx, sy, th * pos[2], hx, hy, dh, vx, vy, dv, lead[0], lead[1], gamma, thesis
    )
    out[3], out[4], out[5] = x, y, z_ref
    for i in range(3):
        out[i] = bounded_velocity_law(pos[i], vel[i], out[3 + i], kp, kd, m)
