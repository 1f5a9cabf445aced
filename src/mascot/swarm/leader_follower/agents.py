"""The agents of the leader-follower NMPC swarm (ch. 4, and ch. 5 with another reference): a
leader that tracks its reference and decides the swarm state, and its followers.

Each agent owns its NMPC (`controllers.coverage_nmpc`, Eqs. (4.2)-(4.18)), its safety filter
and, for the leader, where its reference comes from (a `LeaderReference`: a point along a
predefined path in ch. 4, the online coverage planner in ch. 5). It knows the swarm's
configuration (how many agents, its actuation-graph neighbours, the weights, where every agent
takes off) but nobody's state: that comes in messages. A control step takes four exchange
rounds (`schedule`):

0. every agent broadcasts its measured state (position, last input) and the plan it made at
   the previous sample (`StateMsg`, `PlanMsg`);
1. each follower judges the risk of detachment (Sec. 4.3) from its own position and its
   actuation-graph neighbours' states, and reports its worst ratio to the leader (`RiskMsg`);
2. the leader decides the swarm state (tracking or recovery, with hysteresis) from the
   reports, broadcasts it (`SwarmStateMsg`), solves its NMPC and commands;
3. each follower solves its NMPC with the others' plans and the swarm state, and commands.

Every agent filters its command against the others' states (the safety filter needs their
position and last input of this sample), then plans its next broadcast. With the ideal
transport this is the synchronous scheme of Sec. 4.4 exactly: the other agents' predictions are
a sample old, the state decision is the one a central supervisor would take from the true
positions.

An agent decides with whatever has arrived (the newest message of each kind from each agent,
by stamp; duplicates change nothing):

- a state not heard this step: the last one, dead-reckoned at its last input over the steps
  since (never heard: the agent's take-off position, at rest). The safety filter's guarantee
  (4.5) assumes exact states from everyone, so it lapses while a state is stale: the agent
  reports how many it used (`stale_states`), and the metrics say whether any decision was
  made on one;
- a plan not heard this step: the last one, shifted on and padded by holding its last row,
  as (6.14) (never heard: the agent's estimated position, held over the horizon);
- a risk report (leader) not heard this step: that follower's last one (never: no risk);
- the swarm state (followers) not heard this step: the last one (never: tracking).

Each agent's altitude reference z-bar comes from an `AltitudeReference`: in the thesis
(`BandwidthAltitude`) H(b) of the bandwidth it measures, Eq. (4.19); the ch. 5 baseline gives
the leader its lane's altitude and the followers the leader's (`FollowLeaderAltitude`).
"""

from __future__ import annotations

import time
from typing import Protocol

import numpy as np

from mascot.controllers.coverage_nmpc import CoverageNmpc
from mascot.controllers.safety_filter import SafetyFilter
from mascot.metrics.formation import detachment_ratios
from mascot.runtime.agent import Post, Schedule, StepContext, StepOutput
from mascot.runtime.messages import Message
from mascot.runtime.records import PlanMsg, RiskMsg, StateMsg, SwarmStateMsg
from mascot.swarm.altitude import AltitudeMap
from mascot.swarm.sensing import Measurement

__all__ = [
    "AltitudeReference",
    "BandwidthAltitude",
    "CoverageAgent",
    "FollowLeaderAltitude",
    "FollowerAgent",
    "LeaderAgent",
    "LeaderReference",
]

_WAIT = StepOutput(None, [], {})
_BROADCAST = frozenset({StateMsg, PlanMsg})
_NOTHING: frozenset = frozenset()


class AltitudeReference(Protocol):
    """An agent's altitude reference z-bar, m, from its measurement and the leader's newest
    known position (3,) m (the leader's own measured one, for the leader)."""

    def __call__(self, measurement: Measurement, leader: np.ndarray) -> float: ...


class BandwidthAltitude:
    """z-bar = H(b) of the measured bandwidth, Eq. (4.19): the thesis' altitude reference."""

    def __init__(self, altitude: AltitudeMap) -> None:
        self.altitude = altitude

    def __call__(self, measurement: Measurement, leader: np.ndarray) -> float:
        return self.altitude(measurement.bandwidth)


class FollowLeaderAltitude:
    """z-bar = the leader's newest broadcast altitude: the swarm flies at the leader's."""

    def __call__(self, measurement: Measurement, leader: np.ndarray) -> float:
        return float(leader[2])


class CoverageAgent:
    """What leader and followers share: the broadcast of state and plan, the safety filter,
    the bookkeeping of the others' newest messages and the estimates built from them.

    start: (N, 3) m, where every agent takes off (part of the mission's configuration).
    """

    def __init__(
        self,
        index: int,
        n_agents: int,
        controller: CoverageNmpc,
        weights: dict[str, np.ndarray],
        *,
        altitude: AltitudeReference,
        safety: SafetyFilter | None,
        start: np.ndarray,
    ) -> None:
        self.index = index
        self.n_agents = n_agents
        self.controller = controller
        self.weights = weights  # "tracking"/"recovery" -> this role's weight vector
        self.altitude = altitude
        self.safety = safety
        self.start = np.array(start, dtype=float)
        self.others = np.array([j for j in range(n_agents) if j != index], dtype=int)
        lim = controller.limits
        box = np.array([lim.uxy_max, lim.uxy_max, lim.uz_max])
        self.bounds = (-box, box)  # the input box (4.6)

    def reset(self, seed: int) -> None:
        self.controller.reset()
        self.recovery = False
        self._recovery_stamp = -1
        self._u_last = np.zeros(3)  # agents start at rest
        self._plan: np.ndarray | None = None  # (Np+1, 3), made at the previous sample
        # The others' newest broadcast states (row = agent) and plans.
        self._pos = self.start.copy()
        self._vel = np.zeros((self.n_agents, 3))
        self._stamp = np.full(self.n_agents, -1)  # step of each agent's newest state, -1 never
        self._plans: dict[int, PlanMsg] = {}

    # --------------------------------------------------------------------- helpers
    def _read(self, inbox: list[Message]) -> None:
        for m in inbox:
            j = m.sender
            if isinstance(m, StateMsg):
                if m.stamp >= self._stamp[j]:
                    self._pos[j] = m.position
                    self._vel[j] = m.velocity
                    self._stamp[j] = m.stamp
            elif isinstance(m, PlanMsg):
                if j not in self._plans or m.stamp >= self._plans[j].stamp:
                    self._plans[j] = m
            elif isinstance(m, SwarmStateMsg):
                if m.stamp >= self._recovery_stamp:
                    self.recovery, self._recovery_stamp = m.recovery, m.stamp
            else:
                self._receive(m)

    def _receive(self, m: Message) -> None:
        raise TypeError(f"agent {self.index} got an unexpected {type(m).__name__}")

    def _heard(self) -> np.ndarray:
        """(N,) bool, agents whose state has ever reached this one."""
        return self._stamp >= 0

    def _estimate(self, k: int) -> tuple[np.ndarray, np.ndarray, int]:
        """(positions (N, 3) m, last inputs (N, 3) m/s) of every agent as this one knows them
        at step k, and how many of the others' are stale (not sent at k): a stale state is
        dead-reckoned at its last input (module docstring)."""
        stale = self._stamp[self.others] < k
        if not stale.any():
            return self._pos, self._vel, 0
        pos = self._pos.copy()
        rows = self.others[stale]
        age = (k - np.maximum(self._stamp[rows], 0))[:, None]
        heard = (self._stamp[rows] >= 0)[:, None]
        pos[rows] += np.where(heard, age * self.controller.ts * self._vel[rows], 0.0)
        return pos, self._vel, int(stale.sum())

    def _broadcast(self, k: int, position: np.ndarray) -> list[Post]:
        plan = self._plan
        if plan is None:  # before it has planned, an agent's prediction is "stay where I am"
            plan = np.repeat(position[None], self.controller.n_p + 1, axis=0)
        self._pos[self.index], self._vel[self.index] = position, self._u_last
        self._stamp[self.index] = k
        return [
            Post(StateMsg(self.index, k, position, self._u_last)),
            Post(PlanMsg(self.index, k, plan)),
        ]

    def _decide(self, k: int, m: Measurement, p: np.ndarray, z_ref: float, info: dict):
        """Solve, filter, plan the next broadcast; the command and the trace's info."""
        ctrl = self.controller
        t0 = time.perf_counter()
        u, ok = ctrl.compute(m.position, p)
        solve_ms = (time.perf_counter() - t0) * 1e3
        active, stale = False, 0
        if self.safety is not None:
            pos, vel, stale = self._estimate(k)
            u = u.copy()
            u[:2], active = self.safety.filter(
                m.position[:2],
                self._u_last[:2],
                u[:2],
                pos[self.others, :2],
                vel[self.others, :2],
            )
        u = self._saturate(u)
        ctrl.applied(u)  # the next solve's J_du (and (4.7)) start from what was applied
        self._plan = ctrl.predicted_states(m.position, ctrl.n_p + 1)
        self._u_last = u
        info.update(
            z_ref=z_ref,
            solve_ms=solve_ms,
            solver_failed=not ok,
            safety_active=active,
            stale_states=stale,
            recovery=self.recovery,
        )
        return StepOutput(u, [], info)

    def _saturate(self, u: np.ndarray) -> np.ndarray:
        """The command within the input box (4.6) and the rate bound (4.7) from the last
        applied input, as an actuator saturates: the QP meets them only to its tolerance
        (up to 1e-9 m/s above the bound was measured), the plant must meet them exactly."""
        lim = self.controller.limits
        box = self.bounds[1]
        lo = np.maximum(-box, self._u_last - lim.du_max)
        hi = np.minimum(box, self._u_last + lim.du_max)
        return np.minimum(np.maximum(u, lo), hi)


class LeaderReference(Protocol):
    """Where the leader's reference X-bar comes from: a predefined path (ch. 4) or the online
    coverage planner (ch. 5)."""

    def reset(self) -> None:
        """Forget a previous run."""

    def horizon(self, k: int, swarm: np.ndarray, recovery: bool) -> np.ndarray:
        """X-bar(t+1..t+Np), (Np, 2) m, from the swarm's positions (N, 3) m as the leader
        knows them (its own measured, the others' newest broadcast)."""

    def advance(self, recovery: bool) -> dict:
        """Move on after the sample (held in recovery); the trace's info, with "done" (the
        mission is complete)."""


class LeaderAgent(CoverageAgent):
    """Agent 0: tracks its reference (J_1,T (4.9)) and decides the swarm state."""

    SCHEDULE: Schedule = (_BROADCAST, _NOTHING, frozenset({SwarmStateMsg}))

    def __init__(
        self,
        n_agents: int,
        controller: CoverageNmpc,
        weights: dict[str, np.ndarray],
        *,
        reference: LeaderReference,
        enter_ratio: float,
        exit_ratio: float,
        stall_steps: int | None = None,
        **kw,
    ) -> None:
        super().__init__(0, n_agents, controller, weights, **kw)
        self.reference = reference
        self.enter_ratio = enter_ratio
        self.exit_ratio = exit_ratio
        self.stall_steps = stall_steps  # end a recovery after this many samples caught up

    def reset(self, seed: int) -> None:
        super().reset(seed)
        self.reference.reset()
        self._risk = np.zeros(self.n_agents)  # each follower's newest reported ratio
        self._risk_stamp = np.full(self.n_agents, -1)
        self._caught_up = 0  # samples in recovery with every ratio at most enter_ratio

    def schedule(self, k: int) -> Schedule:
        return self.SCHEDULE

    def _receive(self, m: Message) -> None:
        if isinstance(m, RiskMsg):
            if m.stamp >= self._risk_stamp[m.sender]:
                self._risk[m.sender], self._risk_stamp[m.sender] = m.ratio, m.stamp
        else:
            super()._receive(m)

    def _swarm_state(self, worst: float) -> bool:
        """Recovery (True) or tracking from the worst reported ratio, with hysteresis (Sec.
        4.3) and the optional stall exit (`RecoveryConfig.stall_s`)."""
        if not self.recovery:
            return worst > self.enter_ratio
        self._caught_up = self._caught_up + 1 if worst <= self.enter_ratio else 0
        if self.stall_steps is not None and self._caught_up >= self.stall_steps:
            self._caught_up = 0
            return False
        return worst >= self.exit_ratio

    def step(self, ctx: StepContext, measurement: Measurement, inbox: list[Message]) -> StepOutput:
        k = ctx.k
        self._read(inbox)
        if ctx.round == 0:
            return StepOutput(None, self._broadcast(k, measurement.position), {})
        if ctx.round == 1:
            return _WAIT
        self.recovery = self._swarm_state(float(self._risk.max()))
        self._recovery_stamp = k
        state = "recovery" if self.recovery else "tracking"
        swarm, _, _ = self._estimate(k)
        ref = self.reference.horizon(k, swarm, self.recovery)
        z_ref = self.altitude(measurement, measurement.position)
        ctrl = self.controller
        p = ctrl.parameters(z_ref, self.weights[state], path_ref=ref)
        out = self._decide(k, measurement, p, z_ref, {})
        out.info.update(self.reference.advance(self.recovery))
        return StepOutput(out.command, [Post(SwarmStateMsg(0, k, self.recovery))], out.info)


class FollowerAgent(CoverageAgent):
    """Agent i > 0: keeps its footprint overlapping the leader's and its actuation-graph
    neighbours' (J_i,T (4.10), J_i,S (4.17)) and away from every other agent (4.5)."""

    SCHEDULE: Schedule = (_BROADCAST, frozenset({RiskMsg}), _NOTHING, _NOTHING)

    def __init__(
        self,
        index: int,
        n_agents: int,
        controller: CoverageNmpc,
        weights: dict[str, np.ndarray],
        *,
        neighbours: np.ndarray,
        tan_half: float,
        **kw,
    ) -> None:
        super().__init__(index, n_agents, controller, weights, **kw)
        self.neighbours = np.asarray(neighbours, dtype=int)  # actuation-graph neighbours
        self.neighbour_mask = np.isin(self.others, self.neighbours).astype(float)
        self.tan_half = tan_half
        self._edges = np.array([sorted((index, j)) for j in self.neighbours], dtype=int)

    def schedule(self, k: int) -> Schedule:
        return self.SCHEDULE

    def _risk(self, k: int) -> float:
        """Worst rho_ij over the neighbours heard from (`metrics.formation.detachment_ratios`),
        on the states as this agent knows them at step k."""
        heard = self._heard()[self.neighbours]
        if not heard.any():
            return 0.0
        pos, _, _ = self._estimate(k)
        return float(detachment_ratios(pos, self._edges[heard], self.tan_half).max())

    def _predictions(self, k: int) -> np.ndarray:
        """The others' plans for samples k+1..k+Np, (N-1, Np, 3); a plan older than this
        sample is shifted on and padded by holding its last row; an agent never heard from is
        predicted to stay where it is estimated to be."""
        n_p = self.controller.n_p
        out = np.empty((len(self.others), n_p, 3))
        estimate = None
        for row, j in enumerate(self.others):
            plan = self._plans.get(j)
            if plan is None:
                if estimate is None:
                    estimate, _, _ = self._estimate(k)
                out[row] = estimate[j]
                continue
            first = k + 1 - plan.stamp
            if first + n_p <= len(plan.positions):
                out[row] = plan.positions[first : first + n_p]
            else:
                idx = np.minimum(np.arange(first, first + n_p), len(plan.positions) - 1)
                out[row] = plan.positions[idx]
        return out

    def step(self, ctx: StepContext, measurement: Measurement, inbox: list[Message]) -> StepOutput:
        k = ctx.k
        self._read(inbox)
        if ctx.round == 0:
            return StepOutput(None, self._broadcast(k, measurement.position), {})
        if ctx.round == 1:
            return StepOutput(None, [Post(RiskMsg(self.index, k, self._risk(k)), (0,))], {})
        if ctx.round == 2:
            return _WAIT
        state = "recovery" if self.recovery else "tracking"
        z_ref = self.altitude(measurement, self._pos[0])
        p = self.controller.parameters(
            z_ref,
            self.weights[state],
            others=self._predictions(k),
            neighbour_mask=self.neighbour_mask,
        )
        return self._decide(k, measurement, p, z_ref, {})
