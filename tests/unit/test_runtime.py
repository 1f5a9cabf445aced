"""The agent runtime: message encoding, the ideal transport, the lockstep executor, the
agent conformance check and the trace file."""

import math
from dataclasses import asdict, dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.models.dynamics import SingleIntegrator
from mascot.runtime.agent import Post, StepContext, StepOutput
from mascot.runtime.executor import MAX_ROUNDS, LockstepExecutor, ProtocolError
from mascot.runtime.messages import MESSAGE_TYPES, Message, array, decode, message
from mascot.runtime.plant import ModelPlant
from mascot.runtime.records import (
    PlanMsg,
    ReferenceMsg,
    RiskMsg,
    StateMsg,
    SwarmStateMsg,
    TrajectoryMsg,
)
from mascot.runtime.transport import IdealTransport, LossyTransport
from mascot.seeds import child_seeds
from mascot.swarm.trace import SwarmTrace
from mascot.testing import check_agent

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
vec = st.lists(floats, min_size=3, max_size=3).map(np.array)
ids = st.integers(0, 2**16 - 1)
stamps = st.integers(0, 2**32 - 1)


@settings(max_examples=60, deadline=None)
@given(
    ids,
    stamps,
    vec,
    vec,
    st.integers(0, 40).flatmap(
        lambda n: st.lists(floats, min_size=3 * n, max_size=3 * n).map(
            lambda v: np.array(v).reshape(-1, 3)
        )
    ),
    floats,
    st.booleans(),
)
def test_every_record_round_trips_with_its_exact_size(sender, stamp, p, v, plan, x, flag):
    msgs = [
        StateMsg(sender, stamp, p, v),
        PlanMsg(sender, stamp, plan),
        RiskMsg(sender, stamp, x),
        SwarmStateMsg(sender, stamp, flag),
        ReferenceMsg(sender, stamp, p[:2]),
        TrajectoryMsg(sender, stamp, np.hstack([plan, plan])),
    ]
    assert {type(m) for m in msgs} == set(MESSAGE_TYPES.values())  # every registered type
    for m in msgs:
        data = m.encode()
        assert len(data) == m.nbytes
        back = decode(data)
        assert back.equals(m) and (back.sender, back.stamp) == (sender, stamp)


def test_sizes_are_the_documented_layout():
    # header 8 B; StateMsg: two 3-vectors of f8; PlanMsg: u16 length + 6 x 3 f8; bool 1 B.
    assert StateMsg(1, 0, np.zeros(3), np.zeros(3)).nbytes == 8 + 48
    assert PlanMsg(1, 0, np.zeros((6, 3))).nbytes == 8 + 2 + 144
    assert SwarmStateMsg(0, 0, True).nbytes == 9
    assert TrajectoryMsg(0, 0, np.zeros((20, 6))).nbytes == 8 + 2 + 20 * 6 * 8  # 6 x H_P f8
    assert StateMsg(1, 7, np.arange(3.0), np.zeros(3)).encode()[:8] == bytes(
        [StateMsg.TYPE_ID, 1, 1, 0, 7, 0, 0, 0]
    )  # little-endian header: type, layout version, u16 sender, u32 stamp


def test_malformed_bytes_are_refused():
    data = StateMsg(1, 0, np.zeros(3), np.zeros(3)).encode()
    with pytest.raises(ValueError, match="trailing"):
        decode(data + b"\0")
    with pytest.raises(ValueError, match="unknown message type"):
        decode(bytes([250]) + data[1:])
    with pytest.raises(ValueError, match="taken"):
        message(StateMsg.TYPE_ID)(type("Again", (Message,), {"__annotations__": {}}))


def test_the_ideal_transport_delivers_in_order_and_counts_each_send_once():
    t = IdealTransport()
    t.reset(3)
    a, b = RiskMsg(0, 0, 0.1), RiskMsg(1, 0, 0.2)
    t.send(a, None)  # broadcast: everyone but the sender
    t.send(b, (0,))
    assert t.deliver(0) == [b] and t.deliver(1) == [a] and t.deliver(2) == [a]
    assert t.deliver(1) == []  # delivered once
    assert t.messages_sent.tolist() == [1, 1, 0]
    assert t.bytes_sent.tolist() == [a.nbytes, b.nbytes, 0]


class Echo:
    """Round 0: broadcast its position; round 1: command the mean of what it heard, plus a
    seeded random term (so the seed matters)."""

    bounds = (np.full(3, -np.inf), np.full(3, np.inf))
    SCHEDULE = (frozenset({StateMsg}), frozenset())

    def __init__(self, index):
        self.index = index

    def reset(self, seed):
        self.rng = np.random.default_rng(seed)

    def schedule(self, k):
        return self.SCHEDULE

    def step(self, ctx, measurement, inbox):
        if ctx.round == 0:
            msg = StateMsg(self.index, ctx.k, measurement, np.zeros(3))
            return StepOutput(None, [Post(msg)], {})
        heard = np.mean([m.position for m in inbox], axis=0) if inbox else measurement
        u = 0.5 * (heard - measurement) + 1e-3 * self.rng.standard_normal(3)
        return StepOutput(u, [], {"heard": len(inbox)})


def _sense(k, t, plant):
    return list(plant.positions.copy())


def _run(agents, seed=0, steps=20, transport=None, **kw):
    x0 = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0]])[: len(agents)]
    plant = ModelPlant(SingleIntegrator(0.1), x0)
    ex = LockstepExecutor(agents, plant, _sense, ts=0.1, transport=transport)
    return ex.run(steps, seed=seed, **kw)


def test_the_executor_runs_the_declared_rounds_and_is_deterministic():
    a = _run([Echo(i) for i in range(3)], record_calls=[1])
    b = _run([Echo(i) for i in range(3)])
    c = _run([Echo(i) for i in range(3)], seed=1)
    assert a.rounds.tolist() == [2] * 20
    assert (a.info["heard"] == 2).all()  # each heard the two others, not itself
    np.testing.assert_array_equal(a.states, b.states)
    assert not np.array_equal(a.states, c.states)  # the seed reaches the agents
    # 3 agents consensing: the centroid is kept up to the random terms, they contract.
    spread = np.ptp(a.states[-1], axis=0).max()
    assert spread < 0.3 * np.ptp(a.states[0], axis=0).max()  # 0.925^20 = 0.21
    assert a.messages_sent.tolist() == [20, 20, 20]
    calls = a.calls[1]
    assert len(calls) == 40 and calls[0].command is None
    # The executor tells the agent where it is: step, time, round.
    assert [c.ctx for c in calls[:4]] == [
        StepContext(0, 0.0, 0), StepContext(0, 0.0, 1), StepContext(1, 0.1, 0),
        StepContext(1, 0.1, 1),
    ]  # fmt: skip


def test_agents_with_fewer_rounds_are_not_stepped_in_the_others_later_rounds():
    class Quick(Echo):  # decides in one round, from what arrived before
        SCHEDULE = (frozenset(),)

        def step(self, ctx, measurement, inbox):
            assert ctx.round == 0
            return StepOutput(np.zeros(3), [], {"heard": len(inbox)})

    trace = _run([Echo(0), Quick(1), Echo(2)], record_calls=[1])
    assert trace.rounds.tolist() == [2] * 20 and len(trace.calls[1]) == 20
    # Quick hears, at step k, the states posted in round 0 of step k - 1 (after its call).
    assert trace.agent_info[1]["heard"].tolist() == [0] + [2] * 19


@pytest.mark.parametrize(
    "fault, message",
    [
        ("mute", "no command in its last round"),
        ("early", "a command before its last round"),
        ("undeclared", "does not declare"),
        ("long", f"at most {MAX_ROUNDS}"),
    ],
)
def test_an_agent_that_breaks_its_schedule_is_a_protocol_error(fault, message):
    class Broken(Echo):
        def schedule(self, k):
            return (frozenset(),) * (MAX_ROUNDS + 1) if fault == "long" else self.SCHEDULE

        def step(self, ctx, measurement, inbox):
            out = super().step(ctx, measurement, inbox)
            if fault == "mute":
                return StepOutput(None, out.outbox, {})
            if fault == "early":
                return StepOutput(np.zeros(3), out.outbox, {})
            if fault == "undeclared" and ctx.round == 1:
                return StepOutput(out.command, [Post(RiskMsg(self.index, ctx.k, 0.0))], {})
            return out

    with pytest.raises(ProtocolError, match=message):
        _run([Echo(0), Broken(1)])


def test_the_stop_rule_ends_the_run_after_its_step():
    trace = _run([Echo(i) for i in range(2)], stop=lambda k, x, info: k == 4)
    assert trace.stopped and trace.commands.shape == (5, 2, 3) and len(trace.states) == 6


def test_check_agent_passes_an_honest_agent_and_catches_the_dishonest():
    trace = _run([Echo(i) for i in range(3)], record_calls=[2])
    seed = child_seeds(0, 3)[2]
    check_agent(lambda: Echo(2), trace.calls[2], seed=seed)
    with pytest.raises(AssertionError, match="depends on something"):
        check_agent(lambda: Echo(2), trace.calls[2], seed=seed + 1)  # not the run's seed

    world = {"x": 0.0}

    class Peeking(Echo):  # reads a global the replay does not reproduce
        def step(self, ctx, measurement, inbox):
            out = super().step(ctx, measurement, inbox)
            world["x"] += 1.0
            if out.command is None:
                return out
            return StepOutput(out.command + world["x"], [], out.info)

    world_trace = _run([Echo(0), Echo(1), Peeking(2)], record_calls=[2])
    world["x"] = 0.0
    with pytest.raises(AssertionError, match="depends on something"):
        check_agent(lambda: Peeking(2), world_trace.calls[2], seed=seed)

    @dataclass(frozen=True)
    class Raw(Message):  # a dataclass that is not a registered message
        value: float

    class Unregistered(Echo):
        def step(self, ctx, measurement, inbox):
            out = super().step(ctx, measurement, inbox)
            return StepOutput(out.command, [Post(Raw(2, 0, 1.0))], out.info)

    with pytest.raises(ProtocolError, match="does not declare"):
        _run([Echo(0), Echo(1), Unregistered(2)])
    with pytest.raises(AssertionError, match="not a registered message"):
        check_agent(lambda: Unregistered(2), trace.calls[2], seed=seed)


def test_check_agent_catches_an_agent_that_needs_every_message():
    """An agent that fails on an empty or partial inbox (here: it indexes the others' states
    by position in its inbox) passes the replay but not the lost-message legs."""

    class Fragile(Echo):
        def step(self, ctx, measurement, inbox):
            if ctx.round == 0:
                return super().step(ctx, measurement, inbox)
            first, second = inbox[0].position, inbox[1].position  # two states, always
            return StepOutput(0.5 * (first + second) / 2 - 0.5 * measurement, [], {})

    trace = _run([Echo(0), Echo(1), Fragile(2)], record_calls=[2])
    with pytest.raises(AssertionError, match="with an empty inbox: the agent raised IndexError"):
        check_agent(lambda: Fragile(2), trace.calls[2], seed=child_seeds(0, 3)[2])

    class Unbounded(Echo):  # its command leaves the bounds it declares
        bounds = (np.full(3, -0.1), np.full(3, 0.1))

    trace = _run([Echo(0), Echo(1), Unbounded(2)], record_calls=[2])
    with pytest.raises(AssertionError, match="leaves the bounds"):
        check_agent(lambda: Unbounded(2), trace.calls[2], seed=child_seeds(0, 3)[2])


def test_array_fields_may_vary_only_in_their_leading_dimension():
    with pytest.raises(ValueError, match="leading"):
        array(3, None)


def test_the_lossy_transport_without_loss_or_delay_is_the_ideal_one():
    ideal = _run([Echo(i) for i in range(3)], seed=4)
    lossless = _run([Echo(i) for i in range(3)], seed=4, transport=LossyTransport())
    np.testing.assert_array_equal(lossless.states, ideal.states)
    np.testing.assert_array_equal(lossless.bytes_sent, ideal.bytes_sent)


class Stamps(Echo):
    """Records the stamps of what it hears in each step's deciding round."""

    def reset(self, seed):
        super().reset(seed)
        self.heard = []

    def step(self, ctx, measurement, inbox):
        if ctx.round == 1:
            self.heard.append((ctx.k, sorted(m.stamp for m in inbox)))
        return super().step(ctx, measurement, inbox)


def _lossy_run(loss, delay, seed=0, steps=400):
    agents = [Stamps(i) for i in range(3)]
    transport = LossyTransport(loss=loss, delay_steps=delay)
    trace = _run(agents, seed=seed, steps=steps, transport=transport)
    return agents, transport, trace


def test_a_delay_in_steps_delivers_each_message_that_many_steps_after_the_ideal_channel():
    """Round 0 posts states that the ideal channel delivers in round 1 of the same step; with
    a delay of 2 steps they arrive in round 1 of the step two later."""
    agents, transport, _ = _lossy_run(0.0, 2, steps=10)
    for k, stamps in agents[0].heard:
        # what was posted in step k - 2 (by the two others), nothing newer
        assert stamps == ([k - 2, k - 2] if k >= 2 else [])
    assert transport.messages_lost.sum() == 0
    ideal, _, _ = _lossy_run(0.0, 0, steps=10)
    assert all(stamps == [k, k] for k, stamps in ideal[0].heard)


def test_losses_are_seeded_and_have_the_asked_rate():
    _, t1, a = _lossy_run(0.2, 0, seed=7)
    _, t2, b = _lossy_run(0.2, 0, seed=7)
    np.testing.assert_array_equal(a.states, b.states)  # the same copies lost
    copies = 400 * 3 * 2  # steps x senders x recipients
    lost = int(t1.messages_lost.sum())
    assert lost + int(t1.delivered.sum()) == copies
    # binomial(2400, 0.2): mean 480, sd 19.6; 5 sd either side
    assert abs(lost - 480) < 5 * 19.6
    assert t1.bytes_sent.tolist() == a.bytes_sent.tolist()  # senders pay for lost copies too
    _, none, _ = _lossy_run(1.0, 0, steps=5)
    assert none.delivered.sum() == 0


def test_lossy_transport_refuses_impossible_settings():
    with pytest.raises(ValueError, match="loss"):
        LossyTransport(loss=1.5)
    with pytest.raises(ValueError, match="delay_steps"):
        LossyTransport(delay_steps=-1)


def _arrivals(transport, steps: int = 200):
    """(sent at, arrived at) of one message per step from agent 0 to agent 1, sent in round 0
    and read in round 1 of each step (so the ideal channel delivers it the same step)."""
    transport.reset(2, seed=5)
    got = []
    for k in range(steps + 30):
        transport.tick(k, 0)
        if k < steps:
            transport.send(StateMsg(0, k, np.zeros(3), np.zeros(3)), None)
        transport.tick(k, 1)
        got += [(m.stamp, k) for m in transport.deliver(1)]
    return got


def test_jitter_delays_within_its_bounds_and_reorders():
    got = _arrivals(LossyTransport(delay_steps=1, jitter_steps=3))
    delays = np.array([arrived - sent for sent, arrived in got])
    assert len(got) == 200 and delays.min() >= 1 and delays.max() <= 4
    stamps = [sent for sent, _ in got]
    assert stamps != sorted(stamps)  # some copies overtook earlier ones


def test_without_jitter_copies_arrive_in_order_after_the_fixed_delay():
    got = _arrivals(LossyTransport(loss=0.3, delay_steps=2))
    assert all(arrived - sent == 2 for sent, arrived in got)
    assert [s for s, _ in got] == sorted(s for s, _ in got)
    # 200 copies kept with probability 0.7: within 4 binomial standard deviations (6.5)
    assert 114 <= len(got) <= 166


def _swarm_trace(**kwargs) -> SwarmTrace:
    """A 3-step, 2-agent trace (`kwargs` add or replace fields)."""
    n, steps = 2, 3
    values = dict(
        time=np.arange(steps + 1) * 0.1,
        positions=np.ones((steps + 1, n, 3)),
        inputs=np.zeros((steps, n, 3)),
        bandwidth=np.ones((steps + 1, n)),
        path_ref=np.zeros((steps + 1, 2)),
        path_xy=np.zeros((5, 2)),
        area_vertices=np.zeros((3, 2)),
        bandwidth_grid=np.ones((2, 2)),
        messages_sent=np.zeros(n, int),
        bytes_sent=np.zeros(n, int),
        exchange_rounds=np.ones(steps, int),
        ts_s=0.1,
        aperture_deg=90.0,
        r_safe_m=1.0,
        mission_complete=False,
    )
    return SwarmTrace(**(values | kwargs))


def test_a_trace_written_before_area_vertices_reads_its_area_bounds_as_the_rectangle(tmp_path):
    """Older trace.npz files hold the area as `area_bounds` (xmin, ymin, xmax, ymax)."""
    trace = _swarm_trace()
    old = {k: v for k, v in asdict(trace).items() if k != "area_vertices"}
    np.savez(tmp_path / "trace.npz", **old, area_bounds=np.array([1.0, 2.0, 11.0, 7.0]))
    back = SwarmTrace.read(tmp_path / "trace.npz")
    np.testing.assert_array_equal(back.area_vertices, [[1, 2], [11, 2], [11, 7], [1, 7]])
    np.testing.assert_array_equal(back.area_bounds, [1.0, 2.0, 11.0, 7.0])
    assert back.area_polygon.area == 50.0 and back.area_polygon.exterior.is_ccw
    np.testing.assert_array_equal(back.positions, trace.positions)
    assert back.ts_s == 0.1 and back.mission_complete is False


def test_the_bandwidth_cell_round_trips_and_reads_as_nan_from_an_older_trace(tmp_path):
    trace = _swarm_trace(bandwidth_cell_m=25.0)
    trace.save(tmp_path / "new.npz")
    back = SwarmTrace.read(tmp_path / "new.npz")
    assert type(back.bandwidth_cell_m) is float and back.bandwidth_cell_m == 25.0
    old = {k: v for k, v in asdict(trace).items() if k != "bandwidth_cell_m"}
    np.savez(tmp_path / "old.npz", **old)
    assert math.isnan(SwarmTrace.read(tmp_path / "old.npz").bandwidth_cell_m)
    assert math.isnan(_swarm_trace().bandwidth_cell_m)  # the default
