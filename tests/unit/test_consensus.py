"""SoC consensus dispatch, Eqs. (8.4)-(8.12), and Coulomb counting (8.5)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from mascot.communication.graphs import complete_graph
from mascot.controllers.consensus import (
    MODE_BALANCED,
    MODE_CHARGE,
    MODE_CURTAIL,
    MODE_DEFICIT,
    battery_currents,
    consensus_terms,
    dispatch,
    source_currents,
)
from mascot.models.battery import soc_step

INF = np.full(5, np.inf)
CAP = np.array([50.0, 100.0, 150.0, 200.0, 250.0])
A5 = complete_graph(5)


def test_coulomb_counting_eq_8_5():
    # 50 Ah discharged at 10 A for 1 h loses 10/50 = 0.2 of its charge.
    soc = np.array([0.9])
    for _ in range(3600):
        soc = soc_step(soc, np.array([10.0]), 1.0, np.array([50.0]))
    assert_allclose(soc, [0.7], atol=1e-12)
    assert soc_step(np.array([0.0]), np.array([5.0]), 1.0, np.array([1.0]))[0] == 0.0  # clipped


def test_equal_socs_share_by_capacity_eq_8_8():
    soc = np.full(5, 0.6)
    i, rest = battery_currents(soc, CAP, A5, 0.2, 15.0, 1.0, 1e-4, INF)
    assert_allclose(i, 15.0 * CAP / CAP.sum())
    assert rest == 0.0
    # ... so the SoCs stay equal (8.6)-(8.7)
    assert np.ptp(soc_step(soc, i, 1.0, CAP)) < 1e-15


def test_only_batteries_above_the_others_discharge_eq_8_12():
    soc = np.array([0.9, 0.5, 0.7, 0.8, 0.6])
    delta = consensus_terms(soc, A5, 0.2)
    i, rest = battery_currents(soc, CAP, A5, 0.2, 10.0, 1.0, 1e-4, INF)
    assert_allclose(i.sum(), 10.0)  # normalised over the participants
    assert np.all(i[delta >= 0] == 0.0)  # battery 2 (0.5) and 5 (0.6) stay out
    assert np.all(i[delta < 0] > 0.0)
    # Weights |I_SoC_i| = C_i 3600/dT |Delta_i|, Eq. (8.11).
    w = CAP * 3600 * np.abs(delta) * (delta < 0)
    assert_allclose(i, 10.0 * w / w.sum())
    # Charging: only the batteries below the others take current.
    i, _ = battery_currents(soc, CAP, A5, 0.2, -10.0, 1.0, 1e-4, INF)
    assert np.all(i[delta <= 0] == 0.0) and np.all(i[delta > 0] < 0.0)


def test_empty_and_full_batteries_do_not_act_remark_3():
    soc = np.array([0.0, 0.0, 1.0, 1.0, 0.5])
    i, _ = battery_currents(soc, CAP, A5, 0.2, 5.0, 1.0, 1e-4, INF)
    assert np.all(i[:2] == 0.0)
    i, _ = battery_currents(soc, CAP, A5, 0.2, -5.0, 1.0, 1e-4, INF)
    assert np.all(i[2:4] == 0.0)


def test_saturated_participants_pass_the_rest_on_then_report_it():
    soc = np.array([0.9, 0.5, 0.5, 0.5, 0.5])
    limit = np.full(5, 4.0)
    i, rest = battery_currents(soc, CAP, A5, 0.2, 10.0, 1.0, 1e-4, limit)
    assert i[0] == 4.0 and np.all(i >= 0) and rest == 0.0  # the others take the 6 A left
    assert_allclose(i.sum(), 10.0)
    i, rest = battery_currents(soc, CAP, A5, 0.2, 30.0, 1.0, 1e-4, limit)
    assert_allclose(i, 4.0) and rest == 10.0


def test_modes_and_load_sharing_eq_8_9():
    rating = np.array([10.0, 10.0, 5.0])
    avail = np.array([8.0, 8.0, 4.0])
    full = np.ones(5)
    ib, ir, shed, mode, err = dispatch(
        full, CAP, A5, 0.2, 12.0, avail, rating, 1.0, 1e-4, 1e-3, INF
    )
    assert mode == MODE_CURTAIL and np.all(ib == 0.0)
    assert_allclose(ir, 12.0 * rating / rating.sum())  # (8.9)
    assert_allclose(ir.sum(), 12.0)
    _, ir, shed, mode, _ = dispatch(
        np.zeros(5), CAP, A5, 0.2, 30.0, avail, rating, 1.0, 1e-4, 1e-3, INF
    )
    assert mode == MODE_DEFICIT and shed == 10.0 and np.all(ir == avail)
    *_, mode, _ = dispatch(full * 0.5, CAP, A5, 0.2, 20.0, avail, rating, 1.0, 1e-4, 1e-3, INF)
    assert mode == MODE_BALANCED
    *_, mode, _ = dispatch(full * 0.5, CAP, A5, 0.2, 10.0, avail, rating, 1.0, 1e-4, 1e-3, INF)
    assert mode == MODE_CHARGE
    # A source capped by what it has: the others make up the rest.
    assert_allclose(source_currents(15.0, np.array([8.0, 2.0, 5.0]), rating), [8.0, 2.0, 5.0])
    assert_allclose(source_currents(12.0, np.array([8.0, 2.0, 5.0]), rating).sum(), 12.0)


socs = st.lists(st.floats(0.0, 1.0), min_size=2, max_size=7)


@settings(max_examples=300, deadline=None)
@given(socs, st.floats(0.0, 80.0), st.integers(0, 2**31 - 1))
def test_dispatch_invariants(soc_list, i_load, seed):
    """Any state: no battery charges another, SoC stays in [0, 1], and the bus balances."""
    rng = np.random.default_rng(seed)
    n = len(soc_list)
    soc = np.array(soc_list)
    cap = rng.uniform(0.01, 300.0, n)
    rating = np.array([10.0, 10.0, 5.0])
    avail = rating * rng.uniform(0.0, 1.0, 3)
    limit = rng.choice([np.inf, 5.0, 20.0], n)
    ib, ir, shed, mode, err = dispatch(
        soc, cap, complete_graph(n), 1.0 / (n - 1), i_load, avail, rating, 1.0, 1e-4, 1e-3, limit
    )
    assert not (ib.max() > 0 and ib.min() < 0)  # no circulating current
    assert np.all(np.abs(ib) <= limit + 1e-9)
    assert np.all((ir >= -1e-12) & (ir <= avail + 1e-9))
    after = soc_step(soc, ib, 1.0, cap)
    assert np.all((after >= 0) & (after <= 1))
    # The currents the controller asked for stay within SoC bounds exactly (no clipping needed).
    raw = soc - ib / (cap * 3600.0)
    assert np.all((raw >= -1e-12) & (raw <= 1 + 1e-12))
    # Sources + batteries + shed = load to rounding (1 nA); in Mode 1 up to the tolerance.
    tol = 1e-3 if mode == MODE_BALANCED else 1e-9
    assert abs(ir.sum() + ib.sum() + shed - i_load) <= tol


@settings(max_examples=200, deadline=None)
@given(socs, st.floats(-40.0, 40.0), st.floats(1e-3, 1.0), st.integers(0, 2**31 - 1))
def test_admissible_gains_give_the_same_currents(soc_list, i_error, fraction, seed):
    """(8.12) normalised over the participants: g scales every |I_SoC_i| alike, so it cancels
    (docs/thesis-notes.md) and `consensus.gain = "auto"` may pick any admissible value."""
    rng = np.random.default_rng(seed)
    n = len(soc_list)
    soc, cap = np.array(soc_list), rng.uniform(0.01, 300.0, n)
    limit = rng.choice([np.inf, 5.0, 20.0], n)
    g_max = 1.0 / (n - 1)  # 1/D_max of the complete graph
    a = battery_currents(soc, cap, complete_graph(n), g_max, i_error, 1.0, 1e-4, limit)
    b = battery_currents(soc, cap, complete_graph(n), fraction * g_max, i_error, 1.0, 1e-4, limit)
    assert_allclose(a[0], b[0], rtol=1e-12, atol=1e-12)  # 1 pA
    assert_allclose(a[1], b[1], rtol=1e-12, atol=1e-12)
