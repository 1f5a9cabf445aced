"""The agents of the ch. 4 swarm: a leader on a predefined path and its followers.

Each agent owns its NMPC (`controllers.coverage_nmpc`, Eqs. (4.2)-(4.18)), its safety filter
and, for the leader, its progress along the path. It knows the swarm's configuration (how many
agents, its actuation-graph neighbours, the weights, the path) but nobody's state: that comes
in messages. A control step takes four exchange rounds:

0. every agent broadcasts its measured state (position, last input) and the plan it made at
   the previous sample (`StateMsg`, `PlanMsg`);
1. each follower judges the risk of detachment (Sec. 4.3) from its own position and its
   actuation-graph neighbours' states, and reports its worst ratio to the leader (`RiskMsg`);
2. the leader decides the swarm state (tracking or recovery, with hysteresis) from the
   reports, broadcasts it (`SwarmStateMsg`), solves its NMPC and commands;
3. each follower solves its NMPC with the others' plans and the swarm state, and commands.

Every agent filters its command against the others' broadcast states (the safety filter
needs their position and last input of this sample), then plans its next broadcast.
With the ideal transport this is the synchronous scheme of Sec. 4.4 exactly: the other
agents' predictions are a sample old, the state decision is the one a central supervisor
would take from the true positions.
"""

from __future__ import annotations

import time
from typing import NamedTuple, Protocol

import numpy as np

from mascot.controllers.coverage_nmpc import CoverageNmpc
from mascot.controllers.safety_filter import SafetyFilter
from mascot.environment.bandwidth import reference_altitude
from mascot.metrics.formation import detachment_ratios
from mascot.planners.paths import ArcLengthPath
from mascot.runtime.agent import Post, StepOutput
from mascot.runtime.messages import Message
from mascot.runtime.records import PlanMsg, RiskMsg, StateMsg, SwarmStateMsg

__all__ = [
    "CoverageAgent",
    "FollowerAgent",
    "LeaderAgent",
    "LeaderReference",
    "Measurement",
    "PathReference",
]

_WAIT = StepOutput(None, [], {})


class Measurement(NamedTuple):
    """What an agent's sensors give it each sample: its position (3,) m (GNSS + altimeter)
    and the bandwidth (kbit/s) of the link at that position."""

    position: np.ndarray
    bandwidth: float


class CoverageAgent:
    """What leader and followers share: measuring, the broadcast of state and plan, the
    safety filter, and the bookkeeping of the others' last messages."""

    def __init__(
        self,
        index: int,
        n_agents: int,
        controller: CoverageNmpc,
        weights: dict[str, np.ndarray],
        *,
        b_range: tuple[float, float],
        z_range: tuple[float, float],
        safety: SafetyFilter | None,
    ) -> None:
        self.index = index
        self.n_agents = n_agents
        self.controller = controller
        self.weights = weights  # "tracking"/"recovery" -> this role's weight vector
        self.b_range = b_range
        self.z_range = z_range
        self.safety = safety
        self.others = np.array([j for j in range(n_agents) if j != index], dtype=int)

    def reset(self, seed: int) -> None:
        self.controller.reset()
        self.recovery = False
        self._u_last = np.zeros(3)  # agents start at rest
        self._plan: np.ndarray | None = None  # (Np+1, 3), made at the previous sample
        # The others' last broadcast states (row = agent) and plans.
        self._pos = np.zeros((self.n_agents, 3))
        self._vel = np.zeros((self.n_agents, 3))
        self._heard = np.zeros(self.n_agents, dtype=bool)
        self._plans: dict[int, PlanMsg] = {}
        self._t: float | None = None
        self._round = 0

    # --------------------------------------------------------------------- helpers
    def _next_round(self, t: float) -> int:
        """Index of this call within the control step at time t."""
        if t != self._t:
            self._t, self._round = t, 0
        else:
            self._round += 1
        return self._round

    def _read(self, inbox: list[Message]) -> None:
        for m in inbox:
            if isinstance(m, StateMsg):
                self._pos[m.sender] = m.position
                self._vel[m.sender] = m.velocity
                self._heard[m.sender] = True
            elif isinstance(m, PlanMsg):
                self._plans[m.sender] = m
            elif isinstance(m, SwarmStateMsg):
                self.recovery = m.recovery
            else:
                self._receive(m)

    def _receive(self, m: Message) -> None:
        raise TypeError(f"agent {self.index} got an unexpected {type(m).__name__}")

    def _broadcast(self, k: int, position: np.ndarray) -> list[Post]:
        plan = self._plan
        if plan is None:  # before it has planned, an agent's prediction is "stay where I am"
            plan = np.repeat(position[None], self.controller.n_p + 1, axis=0)
        return [
            Post(StateMsg(self.index, k, position, self._u_last)),
            Post(PlanMsg(self.index, k, plan)),
        ]

    def _decide(self, k: int, m: Measurement, p: np.ndarray, z_ref: float, info: dict):
        """Solve, filter, plan the next broadcast; the command and the trace's info."""
        ctrl = self.controller
        t0 = time.perf_counter()
        u, ok = ctrl.compute(p)
        solve_ms = (time.perf_counter() - t0) * 1e3
        active = False
        if self.safety is not None:
            if not self._heard[self.others].all():
                raise RuntimeError(f"agent {self.index} has not heard every other agent's state")
            u = u.copy()
            u[:2], active = self.safety.filter(
                m.position[:2],
                self._u_last[:2],
                u[:2],
                self._pos[self.others, :2],
                self._vel[self.others, :2],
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
            recovery=self.recovery,
        )
        return StepOutput(u, [], info)

    def _saturate(self, u: np.ndarray) -> np.ndarray:
        """The command within the input box (4.6) and the rate bound (4.7) from the last
        applied input, as an actuator saturates: the QP meets them only to its tolerance
        (up to 1e-9 m/s above the bound was measured), the plant must meet them exactly."""
        lim = self.controller.limits
        box = np.array([lim.uxy_max, lim.uxy_max, lim.uz_max])
        lo = np.maximum(-box, self._u_last - lim.du_max)
        hi = np.minimum(box, self._u_last + lim.du_max)
        return np.minimum(np.maximum(u, lo), hi)

    def _z_ref(self, bandwidth: float) -> float:
        b_min, b_max = self.b_range
        z_min, z_max = self.z_range
        return float(
            reference_altitude(bandwidth, b_min=b_min, b_max=b_max, z_min=z_min, z_max=z_max)
        )


class LeaderReference(Protocol):
    """Where the leader's reference X-bar comes from: a predefined path (ch. 4) or the online
    coverage planner (ch. 5)."""

    def reset(self) -> None:
        """Forget a previous run."""

    def horizon(self, k: int, swarm: np.ndarray, recovery: bool) -> np.ndarray:
        """X-bar(t+1..t+Np), (Np, 2) m, from the swarm's positions (N, 3) m as the leader
        knows them (its own measured, the others' broadcast this sample)."""

    def advance(self, recovery: bool) -> dict:
        """Move on after the sample (held in recovery); the trace's info, with "done" (the
        mission is complete)."""


class PathReference:
    """The ch. 4 reference: a point advancing at `speed` m/s along a predefined path."""

    def __init__(self, path: ArcLengthPath, speed: float, ts: float, n_p: int) -> None:
        self.path = path
        self.speed = speed
        self.ts = ts
        self.n_p = n_p

    def reset(self) -> None:
        self.sigma = 0.0  # m, arc length of the leader's reference on the path

    def horizon(self, k: int, swarm: np.ndarray, recovery: bool) -> np.ndarray:
        return self.path.point(self.sigma + self.speed * self.ts * np.arange(1, self.n_p + 1))

    def advance(self, recovery: bool) -> dict:
        if not recovery:  # the leader holds its path progress in recovery (J_1,S)
            self.sigma = min(self.sigma + self.speed * self.ts, self.path.length)
        at_end = self.sigma >= self.path.length
        return {"path_point": self.path.point(self.sigma), "at_end": at_end}


class LeaderAgent(CoverageAgent):
    """Agent 0: tracks its reference (J_1,T (4.9)) and decides the swarm state."""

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
        self._risks: list[float] = []
        self._caught_up = 0  # samples in recovery with every ratio at most enter_ratio

    def _receive(self, m: Message) -> None:
        if isinstance(m, RiskMsg):
            self._risks.append(m.ratio)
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

    def step(self, t: float, measurement: Measurement, inbox: list[Message]) -> StepOutput:
        r = self._next_round(t)
        k = int(round(t / self.controller.ts))
        self._read(inbox)
        if r == 0:
            self._risks = []
            return StepOutput(None, self._broadcast(k, measurement.position), {})
        if r == 1:
            return _WAIT
        self.recovery = self._swarm_state(max(self._risks, default=0.0))
        state = "recovery" if self.recovery else "tracking"
        self._pos[0] = measurement.position
        ref = self.reference.horizon(k, self._pos, self.recovery)
        z_ref = self._z_ref(measurement.bandwidth)
        ctrl = self.controller
        p = ctrl.parameters(measurement.position, z_ref, self.weights[state], path_ref=ref)
        out = self._decide(k, measurement, p, z_ref, {})
        out.info.update(self.reference.advance(self.recovery))
        return StepOutput(out.command, [Post(SwarmStateMsg(0, k, self.recovery))], out.info)


class FollowerAgent(CoverageAgent):
    """Agent i > 0: keeps its footprint overlapping the leader's and its actuation-graph
    neighbours' (J_i,T (4.10), J_i,S (4.17)) and away from every other agent (4.5)."""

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

    def _risk(self, position: np.ndarray) -> float:
        """Worst rho_ij over the neighbours heard from (`metrics.formation.detachment_ratios`)."""
        heard = self._heard[self.neighbours]
        if not heard.any():
            return 0.0
        self._pos[self.index] = position
        return float(detachment_ratios(self._pos, self._edges[heard], self.tan_half).max())

    def _predictions(self, k: int) -> np.ndarray:
        """The others' plans for samples k+1..k+Np, (N-1, Np, 3); a plan older than this
        sample is shifted on and padded by holding its last row."""
        n_p = self.controller.n_p
        out = np.empty((len(self.others), n_p, 3))
        for row, j in enumerate(self.others):
            plan = self._plans.get(j)
            if plan is None:
                raise RuntimeError(f"agent {self.index} has never heard agent {j}'s plan")
            first = k + 1 - plan.stamp
            if first + n_p <= len(plan.positions):
                out[row] = plan.positions[first : first + n_p]
            else:
                idx = np.minimum(np.arange(first, first + n_p), len(plan.positions) - 1)
                out[row] = plan.positions[idx]
        return out

    def step(self, t: float, measurement: Measurement, inbox: list[Message]) -> StepOutput:
        r = self._next_round(t)
        k = int(round(t / self.controller.ts))
        self._read(inbox)
        if r == 0:
            return StepOutput(None, self._broadcast(k, measurement.position), {})
        if r == 1:
            risk = RiskMsg(self.index, k, self._risk(measurement.position))
            return StepOutput(None, [Post(risk, (0,))], {})
        if r == 2:
            return _WAIT
        state = "recovery" if self.recovery else "tracking"
        z_ref = self._z_ref(measurement.bandwidth)
        p = self.controller.parameters(
            measurement.position,
            z_ref,
            self.weights[state],
            others=self._predictions(k),
            neighbour_mask=self.neighbour_mask,
        )
        return self._decide(k, measurement, p, z_ref, {})
