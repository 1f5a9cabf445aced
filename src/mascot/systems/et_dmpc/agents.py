"""The agents of the event-triggered DMPC swarm, thesis Algorithm 2 (Sec. 6.5.3).

Each drone is one agent with one exchange round per step. At step k it

1. stores the plans that reached it in its `SharedKnowledge` (6.13);
2. forward-shifts every neighbour's last plan to step k (6.14): their assumed trajectories;
3. solves its local NMPC (6.7) around them (a follower tracks the leader's assumed
   trajectory plus its formation offset, (6.5); with `feedforward`, also its velocity);
4. computes the deviation e_i(k) of its new plan from the one the others assume (6.15), from
   its own copy of what it last broadcast, and decides by its protocol whether to broadcast;
5. applies u*(k|k).

A plan broadcast at k arrives at k+1 (one round per step), so every agent decides from what
the others broadcast up to k-1, the information pattern of Algorithm 2. The first step has
one more round before that: each agent announces its state (held over the horizon, as a plan
everyone then knows), so the first solves already see the neighbours. Nothing here reads
another agent's state: an agent not heard from (a lost announcement) is absent (placed far
away), and a follower that has not heard the leader holds its own position.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from mascot.communication.triggers import (
    SharedKnowledge,
    event_triggered,
    periodic,
    time_triggered,
    trajectory_deviation,
)
from mascot.controllers.formation_dmpc import FAR_M, StageParams
from mascot.controllers.mpc import Mpc
from mascot.models.dynamics import VelocityLag
from mascot.planners.trajectories import Trajectory
from mascot.runtime.agent import Post, Schedule, StepContext, StepOutput
from mascot.runtime.messages import Message
from mascot.runtime.records import TrajectoryMsg
from mascot.swarm.altitude import AltitudeMap
from mascot.swarm.sensing import Measurement

__all__ = ["DmpcAgent", "TriggerConfig"]

_PLAN = frozenset({TrajectoryMsg})
# The first step has the announcement round before the decision; every other one round.
_FIRST_STEP: Schedule = (_PLAN, _PLAN)
_STEP: Schedule = (_PLAN,)


@dataclass(frozen=True)
class TriggerConfig:
    """The broadcast rule: "event" (6.16), "periodic" every `period` steps, or "time";
    `relative`: normalise the deviation (6.15) by the plan's offsets from the agent."""

    protocol: Literal["event", "periodic", "time"]
    relative: bool
    extrapolate: bool
    epsilon: float
    t_max: int
    period: int
    delta: float

    def broadcast(self, k: int, k_b: int | None, deviation: float) -> bool:
        if self.protocol == "event":
            return event_triggered(k, k_b, deviation, epsilon=self.epsilon, t_max=self.t_max)
        if self.protocol == "periodic":
            return periodic(k, k_b, period=self.period)
        return time_triggered(k, k_b)


class DmpcAgent:
    """Drone `index` (0: the leader, which tracks `reference`; others keep `offset` from it).

    solver: its NMPC (stage parameters laid out as `StageParams(slots)`); d_min: the inflated
    distance (6.17), m; offset(z_leader (H+1,)) -> (H+1, 3) m, the formation offset at the
    leader's assumed altitudes; radius: plan around only the (at most `slots`) nearest agents
    assumed within it, m (None: everyone); v_max: the command bound (6.7d), m/s; feedforward:
    the velocity (and input) reference along the horizon is the rate of the position
    reference (the leader's path; for a follower the leader's assumed plan's velocities and
    its offset's rate), else 0 as (6.9) prints it; reachable: the model, given, plans stage 1
    against each neighbour's reachable set at k + 1 (its state at k as assumed, any command
    in the box: a ball of radius r around its free drift) at d_min + r, so a neighbour's new
    plan, whatever it is, cannot close in past d_min in the next step (with exact shared
    states: the plant is the model and the neighbour broadcast at k - 1).
    """

    def __init__(
        self,
        *,
        index: int,
        n_agents: int,
        solver: Mpc,
        slots: int,
        ts: float,
        horizon: int,
        trigger: TriggerConfig,
        d_min: float,
        altitude_map: AltitudeMap,
        reference: Trajectory | None = None,
        offset: Callable[[np.ndarray], np.ndarray] | None = None,
        radius: float | None = None,
        v_max: float = np.inf,
        feedforward: bool = False,
        reachable: VelocityLag | None = None,
    ) -> None:
        if (reference is None) == (index == 0):
            raise ValueError("the leader (index 0), and only it, has a reference trajectory")
        self.index = index
        self.n_agents = n_agents
        self.solver = solver
        self.layout = StageParams(slots)
        self.ts = ts
        self.horizon = horizon
        self.trigger = trigger
        self.altitude_map = altitude_map
        self.reference = reference
        self.offset = offset
        self.radius = radius
        self.v_max = v_max
        self.feedforward = feedforward
        self.reachable = reachable
        # The distance each stage keeps from the neighbours; with the reachable set, stage 1
        # keeps it from the whole set: d_min + the farthest one step's command moves a drone.
        self._stage_d_min = np.full(horizon + 1, d_min)
        if reachable is not None and horizon >= 1:
            push = reachable.step(np.zeros(6), np.array([v_max, v_max, v_max]))[:3]
            self._stage_d_min[1] += float(np.linalg.norm(push))
        self._others = [j for j in range(n_agents) if j != index]
        self._far = np.full((horizon + 1, 3), FAR_M)
        v = np.full(3, v_max)
        self.bounds = (-v, v)  # the command bound (6.7d)
        self.reset(0)

    def reset(self, seed: int) -> None:
        self.knowledge = SharedKnowledge(ts=self.ts if self.trigger.extrapolate else None)
        self.solver.reset()
        self._u_prev = np.zeros(3)

    def schedule(self, k: int) -> Schedule:
        return _FIRST_STEP if k == 0 else _STEP

    # --------------------------------------------------------------- what it assumes
    def _assumed_states(self, j: int, k: int) -> np.ndarray | None:
        """Agent j's states at stages 0..H as assumed at step k, (H+1, 6), or None if it has
        not been heard from. Stage l >= 1 is x_j(k+l | k_b) (6.14); stage 0 (where no
        constraint applies) repeats stage 1."""
        if self.knowledge.last_broadcast(j) is None:
            return None
        shifted = self.knowledge.assumed(j, k)
        return np.vstack([shifted[:1], shifted])

    def _assumed_positions(self, j: int, k: int) -> np.ndarray | None:
        states = self._assumed_states(j, k)
        return None if states is None else states[:, :3]

    def _neighbours(self, k: int, here: np.ndarray) -> tuple[list[int], np.ndarray]:
        """The agents planned around (nearest first if `radius` prunes) and their assumed
        positions (slots, H+1, 3); empty slots far away."""
        known = [(j, p) for j in self._others if (p := self._assumed_positions(j, k)) is not None]
        if self.radius is not None:
            dist = [float(np.linalg.norm(p[1] - here)) for _, p in known]
            order = np.argsort(dist, kind="stable")
            known = [known[i] for i in order if dist[i] <= self.radius]
        known = known[: self.layout.neighbours]
        others = np.empty((self.layout.neighbours, self.horizon + 1, 3))
        others[:] = self._far
        for slot, (_, p) in enumerate(known):
            others[slot] = p
        planned = [j for j, _ in known]
        if planned and self.reachable is not None and self.horizon >= 1:
            others[: len(planned), 1] = self._drift(planned, k)
        return planned, others

    def _drift(self, agents: list[int], k: int) -> np.ndarray:
        """The agents' positions at k + 1 with a zero command from their states at k as
        assumed (x_j(k | k_b); the announced state at the first step), (m, 3): the centres of
        their reachable sets."""
        states = [
            self.knowledge.assumed(j, max(k - 1, self.knowledge.last_broadcast(j)))[0]
            for j in agents
        ]
        return self.reachable.step(np.array(states), np.zeros(3))[:, :3]

    def _reference(self, t: float, k: int, here: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reference positions and velocities at stages 0..H, (H+1, 3) m and m/s."""
        stages = self.horizon + 1
        if self.reference is not None:
            if not self.feedforward:
                ts = t + self.ts * np.arange(stages)
                return self.reference.positions(ts), np.zeros((stages, 3))
            # one stage either side, for the central difference of the path's rate
            around = self.reference.positions(t + self.ts * np.arange(-1, stages + 1))
            return around[1:-1], (around[2:] - around[:-2]) / (2.0 * self.ts)
        leader = self._assumed_states(0, k)
        if leader is None:  # not heard from the leader: hold still
            return np.tile(here, (stages, 1)), np.zeros((stages, 3))
        offset = self.offset(leader[:, 2])
        if not self.feedforward:
            return leader[:, :3] + offset, np.zeros((stages, 3))
        rate = np.gradient(offset, self.ts, axis=0) if stages > 1 else 0.0 * offset
        return leader[:, :3] + offset, leader[:, 3:6] + rate

    # ----------------------------------------------------------------------- step
    def _hello(self, k: int, state: np.ndarray) -> StepOutput:
        """The first step's first round: announce where it is (its state held over the
        horizon, as a plan), and decide in a second round with the others' announcements.
        Without it every agent's first solve would see no neighbour at all, and drones that
        start near d_safe could close in before the first plans arrive."""
        hover = np.tile(state[:6], (self.horizon, 1))
        self.knowledge.store(self.index, k, hover)
        return StepOutput(None, [Post(TrajectoryMsg(self.index, k, hover))], {})

    def step(self, ctx: StepContext, measurement: Measurement, inbox: list[Message]) -> StepOutput:
        k, t = ctx.k, ctx.t
        for msg in inbox:
            if isinstance(msg, TrajectoryMsg):
                self.knowledge.store(msg.sender, msg.stamp, msg.states)
        state = np.concatenate([measurement.position, measurement.velocity])
        if k == 0 and ctx.round == 0:
            return self._hello(k, state)
        here = state[:3]
        planned, others = self._neighbours(k, here)
        z_bw = self.altitude_map(measurement.bandwidth)
        ref, v_ref = self._reference(t, k, here)
        params = self.layout.pack(
            ref, v_ref, z_bw, measurement.bandwidth, self._stage_d_min, others
        )
        start = time.perf_counter()
        sol = self.solver.solve(np.concatenate([state, self._u_prev]), params)
        solve_ms = 1e3 * (time.perf_counter() - start)

        start = time.perf_counter()
        plan = sol.states[1:, :6]
        k_b = self.knowledge.last_broadcast(self.index)
        deviation = (
            np.inf
            if k_b is None
            else trajectory_deviation(
                plan,
                self.knowledge.assumed(self.index, k),
                delta=self.trigger.delta,
                origin=here if self.trigger.relative else None,
            )
        )
        broadcast = self.trigger.broadcast(k, k_b, deviation)
        outbox: list[Post] = []
        if broadcast:
            self.knowledge.store(self.index, k, plan)
            # To everyone, also when pruning: a broadcast costs the shared channel the same
            # whoever listens, and plans sent to the neighbours only went stale at the others,
            # which then avoided agents where they no longer were (N = 8: formation RMSE
            # 0.35 m against 0.14 m).
            outbox.append(Post(TrajectoryMsg(self.index, k, plan)))
        trigger_ms = 1e3 * (time.perf_counter() - start)

        # The QP meets |u|_inf <= v_max (6.7d) to its tolerance (~1e-9); the actuator command
        # is the bound itself past it.
        u = np.clip(sol.inputs[0], -self.v_max, self.v_max)
        self._u_prev = u
        self.solver.applied(u)
        info: dict[str, Any] = {
            "broadcast": broadcast,
            "deviation": deviation,
            "solve_ms": solve_ms,
            "trigger_ms": trigger_ms,
            "solver_failed": not sol.success,
            "z_bw": z_bw,
            "slack_max": float(np.max(sol.slacks, initial=0.0)),
            "neighbours": len(planned),
        }
        return StepOutput(u, outbox, info)
