"""Trigger predicates and shared knowledge of the event-triggered DMPC, thesis Sec. 6.5.3."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mascot.communication.triggers import (
    SharedKnowledge,
    event_triggered,
    forward_shift,
    periodic,
    time_triggered,
    trajectory_deviation,
)

H_P = 20  # Table 6.2


def plan(seed: int, rows: int = H_P) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(rows, 6))


@given(st.integers(0, 60), st.integers(0, 1000))
def test_forward_shift_is_eq_6_14(shift, seed):
    p = plan(seed)
    out = forward_shift(p, 10, 10 + shift)
    assert out.shape == p.shape
    kept = max(H_P - shift, 0)
    np.testing.assert_array_equal(out[:kept], p[shift:])  # x(k + l | k_b) while known
    np.testing.assert_array_equal(out[kept:], np.repeat(p[-1:], H_P - kept, axis=0))  # held


def test_forward_shift_refuses_the_past():
    with pytest.raises(ValueError, match="before the broadcast"):
        forward_shift(plan(0), 5, 4)


def test_deviation_is_eq_6_15_on_positions_only():
    p = plan(1)
    assert trajectory_deviation(p, p) == 0.0
    q = p.copy()
    q[:, 3:] += 10.0  # velocities do not count
    assert trajectory_deviation(q, p) == 0.0
    q = p.copy()
    q[0, 0] += 3.0
    q[5, 2] -= 4.0  # ||diff||_F = 5
    expected = 5.0 / (np.linalg.norm(p[:, :3]) + 1e-6)
    assert trajectory_deviation(q, p) == pytest.approx(expected, rel=1e-12)
    # delta keeps a plan at the origin finite
    zero = np.zeros((H_P, 6))
    assert trajectory_deviation(zero + 1e-3, zero) == pytest.approx(np.sqrt(3 * H_P) * 1e-3 / 1e-6)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.floats(0.0, 0.5), min_size=1, max_size=200),
    st.floats(0.0, 0.3),
    st.integers(1, 30),
)
def test_event_trigger_never_stays_silent_longer_than_t_max(deviations, epsilon, t_max):
    k_b, sent = None, []
    for k, e in enumerate(deviations):
        if event_triggered(k, k_b, e, epsilon=epsilon, t_max=t_max):
            k_b = k
            sent.append(k)
        else:
            # silent only when (6.16) does not hold
            assert e <= epsilon and k - k_b <= t_max
    assert sent[0] == 0
    gaps = np.diff(sent)
    assert (gaps <= t_max + 1).all()
    if epsilon == 0:  # the time-triggered baseline: every step
        assert sent == list(range(len(deviations)))


def test_time_and_period_triggers():
    assert all(time_triggered(k, k - 1) for k in range(1, 5))
    sent, k_b = [], None
    for k in range(25):
        if periodic(k, k_b, period=10):
            sent.append(k)
            k_b = k
    assert sent == [0, 10, 20]


def test_shared_knowledge_keeps_the_newest_plan_and_shifts_it():
    store = SharedKnowledge()
    with pytest.raises(KeyError):
        store.assumed(2, 0)
    old, new = plan(3), plan(4)
    store.store(2, 7, new)
    store.store(2, 5, old)  # arrives late: ignored
    assert store.last_broadcast(2) == 7
    np.testing.assert_array_equal(store.assumed(2, 9), forward_shift(new, 7, 9))
    new[0, 0] = 99.0  # the store holds its own copy
    assert store.assumed(2, 7)[0, 0] != 99.0
    newer = plan(5)
    store.store(2, 8, newer)  # a step's shift is kept for its readers, until a newer plan
    np.testing.assert_array_equal(store.assumed(2, 9), forward_shift(newer, 8, 9))
    with pytest.raises(ValueError, match="read-only"):
        store.assumed(2, 9)[0, 0] = 0.0  # one reader cannot change what the others read


@given(st.integers(1, 40), st.integers(0, 1000))
def test_dead_reckoning_pads_with_the_last_velocity(shift, seed):
    """forward_shift with ts: rows past the horizon continue the last predicted state at its
    velocity; rows still inside it are the plan's, as with holding."""
    p = plan(seed)
    out = forward_shift(p, 0, shift, ts=0.1)
    held = forward_shift(p, 0, shift)
    kept = max(H_P - shift, 0)
    np.testing.assert_array_equal(out[:kept], held[:kept])
    steps = (np.arange(shift, shift + H_P) - (H_P - 1))[kept:, None]  # samples past the end
    np.testing.assert_allclose(out[kept:, :3], p[-1, :3] + 0.1 * steps * p[-1, 3:6])
    np.testing.assert_array_equal(out[kept:, 3:], held[kept:, 3:])


@given(st.integers(0, 1000), st.floats(-500, 500), st.floats(-500, 500))
def test_relative_deviation_does_not_depend_on_the_origin(seed, cx, cy):
    """(6.15) as printed changes when the frame moves; normalised by the offsets from the
    agent's own position it does not (comm.deviation = "relative")."""
    rng = np.random.default_rng(seed)
    p, q = plan(seed), plan(seed + 1)
    here = rng.normal(size=3)
    shift = np.zeros(6)
    shift[:2] = cx, cy
    a = trajectory_deviation(q, p, origin=here)
    b = trajectory_deviation(q + shift, p + shift, origin=here + shift[:3])
    assert b == pytest.approx(a, rel=1e-6)


@given(st.integers(0, 60), st.integers(0, 1000), st.sampled_from([None, 0.1]))
def test_shared_knowledge_assumes_what_forward_shift_gives(shift, seed, ts):
    """The store's shifted plans (views of the plan padded once) are (6.14)'s, bit for bit,
    with either padding and past twice the horizon."""
    store = SharedKnowledge(ts=ts)
    store.store(1, 4, plan(seed))
    np.testing.assert_array_equal(
        store.assumed(1, 4 + shift), forward_shift(plan(seed), 4, 4 + shift, ts=ts)
    )
