"""When an agent broadcasts its plan (thesis Sec. 6.5.3): pure trigger predicates and the
shared knowledge every agent keeps of the others' last broadcast plans.

A plan is a (H_P, n) array of predicted states x(k_b + 1 | k_b) .. x(k_b + H_P | k_b); its
first three columns are positions. Each agent keeps the same `SharedKnowledge` of itself that
its neighbours keep of it (dead reckoning), so it knows what they assume without asking.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "SharedKnowledge",
    "event_triggered",
    "forward_shift",
    "periodic",
    "time_triggered",
    "trajectory_deviation",
]


def forward_shift(plan: np.ndarray, k_b: int, k: int, *, ts: float | None = None) -> np.ndarray:
    """The plan broadcast at step k_b as assumed at step k >= k_b, Eq. (6.14): rows
    x(k + 1 | k_b) .. x(k + H_P | k_b), padded past the original horizon by holding the last
    predicted state (as the thesis does), or, given the sample time `ts`, by extrapolating the
    last predicted position with the last predicted velocity (columns 3:6; dead reckoning)."""
    if k < k_b:
        raise ValueError(f"step {k} is before the broadcast at step {k_b}")
    plan = np.asarray(plan)
    shift = k - k_b
    kept = plan[min(shift, len(plan)) :]
    beyond = len(plan) - len(kept)  # rows past the original horizon
    shifted = np.concatenate([kept, np.repeat(plan[-1:], beyond, axis=0)])
    if ts is not None and beyond:  # row shift + H - 1 - r is (beyond - r) steps past the last
        steps = np.arange(shift - beyond + 1, shift + 1)
        shifted[len(kept) :, :3] += (steps * ts)[:, None] * plan[-1, 3:6]
    return shifted


def trajectory_deviation(
    plan: np.ndarray,
    assumed: np.ndarray,
    *,
    delta: float = 1e-6,
    origin: np.ndarray | None = None,
) -> float:
    """e_i(k) of Eq. (6.15): the Frobenius norm of the difference of the position columns of
    the new plan and of the assumed one, over that of the assumed one plus delta.

    (6.15) normalises by the assumed positions themselves, so e depends on where the frame's
    origin is: the same deviation counts less far from it. `origin` (3,) m, if given, is
    subtracted from the assumed positions in the normaliser (the numerator does not depend on
    it): with the agent's own position, e is the deviation relative to how far its plan moves.
    """
    p_new, p_old = np.asarray(plan)[:, :3], np.asarray(assumed)[:, :3]
    scale = p_old if origin is None else p_old - np.asarray(origin)[:3]
    return float(np.linalg.norm(p_new - p_old) / (np.linalg.norm(scale) + delta))


def time_triggered(k: int, k_b: int | None) -> bool:
    """The baseline of Sec. 6.5.1: broadcast at every step."""
    return True


def periodic(k: int, k_b: int | None, *, period: int) -> bool:
    """Broadcast every `period` steps (and at the first step)."""
    return k_b is None or k - k_b >= period


def event_triggered(
    k: int, k_b: int | None, deviation: float, *, epsilon: float, t_max: int
) -> bool:
    """Rule (6.16): broadcast iff e_i(k) > epsilon or k - k_b > T_max (and at the first step).

    epsilon = 0 is read as the time-triggered baseline, as Sec. 6.5.3.2 says it is: a plan
    that equals the assumed one to the last bit (e = 0) is broadcast too, so the message count
    equals the baseline's, not only the closed loop.
    """
    return k_b is None or epsilon == 0 or deviation > epsilon or k - k_b > t_max


class SharedKnowledge:
    """The last plan each agent broadcast and when (k_b), as every agent stores it, Eq. (6.13);
    `ts` given: plans are padded by dead reckoning (see `forward_shift`)."""

    def __init__(self, *, ts: float | None = None) -> None:
        # agent -> (k_b, the plan followed by its padding for H_P more steps): an agent reads
        # each neighbour's assumed plan several times a step, and a shift of at most H_P is
        # then a read-only view of it.
        self._plans: dict[int, tuple[int, np.ndarray]] = {}
        self._ts = ts

    def store(self, agent: int, k_b: int, plan: np.ndarray) -> None:
        """Agent `agent` broadcast `plan` at step k_b (a newer broadcast replaces an older)."""
        known = self._plans.get(agent)
        if known is None or k_b >= known[0]:
            plan = np.array(plan, dtype=float)
            padded = np.concatenate([plan, forward_shift(plan, 0, len(plan), ts=self._ts)])
            padded.flags.writeable = False  # shared by every reader
            self._plans[agent] = (k_b, padded)

    def last_broadcast(self, agent: int) -> int | None:
        known = self._plans.get(agent)
        return None if known is None else known[0]

    def assumed(self, agent: int, k: int) -> np.ndarray:
        """Agent `agent`'s trajectory as everyone assumes it at step k, Eq. (6.14)."""
        if agent not in self._plans:
            raise KeyError(f"no plan of agent {agent} has been received")
        k_b, padded = self._plans[agent]
        horizon = len(padded) // 2
        shift = k - k_b
        if 0 <= shift <= horizon:
            return padded[shift : shift + horizon]
        return forward_shift(padded[:horizon], k_b, k, ts=self._ts)
