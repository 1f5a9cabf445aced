"""One ch. 6 agent on its own (systems.et_dmpc.agents): Algorithm 2's bookkeeping, with a
solver stand-in whose plan the test controls."""

import numpy as np

from mascot.controllers.ocp import OcpSolution
from mascot.runtime.agent import StepContext
from mascot.runtime.records import TrajectoryMsg
from mascot.swarm.altitude import AltitudeMap
from mascot.swarm.sensing import Measurement
from mascot.systems.et_dmpc.agents import DmpcAgent, TriggerConfig

H = 20


class FixedPlan:
    """Returns the same plan (a drone hovering at p) whatever it is asked."""

    def __init__(self, p):
        self.states = np.tile(np.concatenate([p, np.zeros(6)]), (H + 1, 1))

    def reset(self):
        pass

    def applied(self, u):
        pass

    def solve(self, x0, stage_params):
        return OcpSolution(np.zeros((H, 3)), self.states.copy(), np.zeros(3), True, "ok")


def agent(trigger, index=1, solver=None):
    return DmpcAgent(
        index=index,
        n_agents=3,
        solver=solver or FixedPlan(np.array([0.0, 0.0, 2.0])),
        slots=2,
        ts=0.1,
        horizon=H,
        trigger=trigger,
        d_min=2.0,
        altitude_map=AltitudeMap(0.15, 1.0, 0.5, 5.0),
        offset=lambda z: np.zeros((len(z), 3)),
    )


def event(eps=0.05, t_max=20):
    return TriggerConfig("event", True, False, eps, t_max, 10, 1e-6)


def state(p=(0.0, 0.0, 0.0), b=0.5) -> Measurement:
    return Measurement(np.array(p, dtype=float), np.zeros(3), b)


def step(a, k, m, inbox):
    """One control step: the first one has the announcement round before the decision."""
    rounds = a.schedule(k)
    assert len(rounds) == (2 if k == 0 else 1)
    out = a.step(StepContext(k, 0.1 * k, 0), m, inbox)
    if k == 0:
        assert out.command is None and len(out.outbox) == 1  # the first step's announcement
        out = a.step(StepContext(k, 0.0, 1), m, [])
    return out


def run(a, steps):
    sent = []
    for k in range(steps):
        out = step(a, k, state((0, 0, 2.0)), [])
        sent.append(bool(out.outbox))
    return np.flatnonzero(sent)


def test_an_unchanged_plan_is_sent_only_when_t_max_forces_it():
    """The plan is the hover the agent announced at step 0 and never changes (e = 0): it is
    broadcast only when k - k_b > T_max."""
    assert run(agent(event()), 50).tolist() == [21, 42]


def test_eps_zero_broadcasts_every_step_even_an_unchanged_plan():
    assert run(agent(event(eps=0.0)), 10).tolist() == list(range(10))


def test_periodic_broadcasts_every_period():
    """Counted from the announcement at step 0."""
    trigger = TriggerConfig("periodic", True, False, 0.05, 20, 7, 1e-6)
    assert run(agent(trigger), 30).tolist() == [7, 14, 21, 28]


def test_neighbours_plans_are_forward_shifted_from_their_stamp():
    """A plan received with stamp k_b is used at step k as rows k - k_b on (6.14): the NMPC
    is given the leader's positions x(k + l | k_b) as the follower's reference."""
    seen = {}

    class Recorder(FixedPlan):
        def solve(self, x0, stage_params):
            seen["ref"] = stage_params[:, :3].copy()
            return super().solve(x0, stage_params)

    a = agent(event(), solver=Recorder(np.zeros(3)))
    leader_plan = np.zeros((H, 6))
    leader_plan[:, 0] = 0.1 * np.arange(1, H + 1)  # x(3 + r + 1 | 3) = 0.1 (r + 1)
    m = state()
    step(a, 0, m, [])
    step(a, 3, m, [TrajectoryMsg(0, 3, leader_plan)])
    np.testing.assert_allclose(seen["ref"][1:, 0], leader_plan[:, 0])
    step(a, 8, m, [])  # five steps later, nothing new
    expected = np.minimum(0.1 * np.arange(6, H + 6), 2.0)  # shifted, then the last row held
    np.testing.assert_allclose(seen["ref"][1:, 0], expected)


def test_an_older_plan_arriving_late_does_not_replace_a_newer_one():
    a = agent(event())
    new, old = np.ones((H, 6)), np.zeros((H, 6))
    m = state()
    step(a, 0, m, [])
    step(a, 5, m, [TrajectoryMsg(0, 4, new), TrajectoryMsg(0, 2, old)])
    assert a.knowledge.last_broadcast(0) == 4
