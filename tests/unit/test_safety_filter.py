"""The reciprocal braking safety filter keeps (4.5) with zero tolerance, whatever the NMPCs ask."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from mascot.controllers.safety_filter import SafetyFilter, braking_distance, committed_boxes

D, DU, TS = 4.0, 0.1, 0.1  # 2 R_safe (m), |Delta u| bound (m/s per sample), Ts (s) of ch. 4


def test_braking_distance_sums_the_braking_steps():
    """From 0.35 m/s braking applies 0.25, 0.15, 0.05 m/s after the next sample: 0.045 m."""
    assert_allclose(braking_distance(np.array([0.35, -0.35]), du_max=DU, ts=TS), [0.045, 0.045])
    assert braking_distance(np.array([0.1]), du_max=DU, ts=TS)[0] == 0.0  # stops at once
    # Brute force over random speeds: the closed form equals the sum of the braking steps.
    rng = np.random.default_rng(0)
    for u in rng.uniform(0, 2, 50):
        steps, v = 0.0, u
        while v > DU:
            v -= DU
            steps += TS * v
        assert_allclose(braking_distance(np.array([u]), du_max=DU, ts=TS)[0], steps, atol=1e-12)


def test_braking_stays_in_the_committed_box():
    """Braking from a box's state gives a box inside it (the invariant's induction step)."""
    rng = np.random.default_rng(1)
    for _ in range(200):
        x, u = rng.uniform(-5, 5, 2), rng.uniform(-1, 1, 2)
        lo, hi = committed_boxes(x, u, du_max=DU, ts=TS)
        b = np.sign(u) * np.maximum(np.abs(u) - DU, 0)
        lo2, hi2 = committed_boxes(x + TS * b, b, du_max=DU, ts=TS)
        assert np.all(lo2 >= lo - 1e-12) and np.all(hi2 <= hi + 1e-12)


def simulate_adversaries(start, commands_fn, steps, u_max):
    """All agents apply the filter to commands chosen by `commands_fn(k, pos)`, clipped to
    the bounds (4.6)/(4.7) as the NMPC would; returns positions (T+1, N, 2) and inputs."""
    f = SafetyFilter(distance=D, du_max=DU, ts=TS)
    n = len(start)
    pos, u_last = np.array(start, float), np.zeros((n, 2))
    track, inputs = [pos.copy()], []
    for k in range(steps):
        want = commands_fn(k, pos)
        want = np.clip(np.clip(want, u_last - DU, u_last + DU), -u_max, u_max)
        u = np.empty_like(want)
        for i in range(n):
            others = np.arange(n) != i
            u[i], _ = f.filter(pos[i], u_last[i], want[i], pos[others], u_last[others])
        pos = pos + TS * u
        u_last = u
        track.append(pos.copy())
        inputs.append(u)
    return np.array(track), np.array(inputs)


def pairwise_min(track):
    d = np.linalg.norm(track[:, :, None] - track[:, None, :], axis=-1)
    iu = np.triu_indices(track.shape[1], 1)
    return d[:, iu[0], iu[1]].min()


def test_head_on_at_full_speed_keeps_the_distance():
    """Two agents flying at each other at 1 m/s from 10 m, and not slowing down by themselves,
    stop 2 R_safe apart: without the filter they would pass through each other."""
    track, _ = simulate_adversaries(
        [[0.0, 0.0], [10.0, 0.0]], lambda k, p: np.array([[1.0, 0.0], [-1.0, 0.0]]), 150, 1.0
    )
    assert pairwise_min(track) >= D
    assert np.linalg.norm(track[-1, 0] - track[-1, 1]) < D + 0.5  # they did come close


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(2, 7),
    seed=st.integers(0, 2**32 - 1),
    mode=st.sampled_from(["at_centre", "random", "chase"]),
)
def test_no_pair_ever_closer_than_the_safety_distance(n, seed, mode):
    """Random starts at least D apart; commands that drive the agents together (towards the
    centre, at random, or each chasing the next) at up to 1 m/s under (4.7)."""
    rng = np.random.default_rng(seed)
    start = [rng.uniform(-15, 15, 2)]
    while len(start) < n:  # rejection sampling of starts >= D apart
        p = rng.uniform(-15, 15, 2)
        if all(np.linalg.norm(p - q) >= D for q in start):
            start.append(p)
    start = np.array(start)

    def commands(k, pos):
        if mode == "at_centre":
            return -pos / np.maximum(np.linalg.norm(pos, axis=1, keepdims=True), 1e-9)
        if mode == "chase":
            return np.roll(pos, -1, axis=0) - pos
        return rng.uniform(-1, 1, (n, 2))

    track, inputs = simulate_adversaries(start, commands, 200, 1.0)
    assert pairwise_min(track) >= D  # zero tolerance: (4.5) is a safety bound
    assert np.all(np.abs(inputs) <= 1.0 + 1e-12)  # (4.6) kept
    du = np.diff(np.concatenate([np.zeros((1, n, 2)), inputs]), axis=0)
    assert np.all(np.abs(du) <= DU + 1e-12)  # (4.7) kept


def test_an_unconstrained_command_passes_unchanged():
    f = SafetyFilter(distance=D, du_max=DU, ts=TS)
    u, changed = f.filter(
        np.zeros(2), np.array([0.5, 0.0]), np.array([0.55, 0.05]),
        np.array([[30.0, 30.0]]), np.zeros((1, 2)),
    )  # fmt: skip
    assert not changed and np.array_equal(u, [0.55, 0.05])
