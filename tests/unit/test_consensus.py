"""SoC consensus dispatch, Eqs. (8.4)-(8.12), and Coulomb counting (8.5)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from mascot.communication.graphs import complete_graph
from mascot.controllers.consensus import (
    MODE_BALANCED,
    MODE_CHARGE,
    MODE_CURTAIL,
    MODE_DEFICIT,
    DispatchParams,
    battery_currents,
    consensus_terms,
    dispatch,
    source_currents,
)
from mascot.models.battery import soc_step

INF = np.full(5, np.inf)
CAP = np.array([50.0, 100.0, 150.0, 200.0, 250.0])
A5 = complete_graph(5)
RATING = np.array([10.0, 10.0, 5.0])


def params(cap=CAP, adjacency=A5, g=0.2, i_limit=INF) -> DispatchParams:
    """dt = 1 s; SoCs within 1e-4 count as equal; |I_error| <= 1 mA is Mode 1."""
    return DispatchParams(cap, adjacency, g, RATING, 1.0, 1e-4, 1e-3, i_limit)


def test_coulomb_counting_eq_8_5():
    # 50 Ah discharged at 10 A for 1 h loses 10/50 = 0.2 of its charge.
    soc = np.array([0.9])
    for _ in range(3600):
        soc = soc_step(soc, np.array([10.0]), 1.0, np.array([50.0]))
    assert_allclose(soc, [0.7], atol=1e-12)
    assert soc_step(np.array([0.0]), np.array([5.0]), 1.0, np.array([1.0]))[0] == 0.0  # clipped


def test_equal_socs_share_by_capacity_eq_8_8():
    soc = np.full(5, 0.6)
    i, rest = battery_currents(soc, 15.0, params())
    assert_allclose(i, [1.0, 2.0, 3.0, 4.0, 5.0], atol=1e-9)  # 15 A x C_i / 750 Ah
    assert rest == 0.0
    # ... so the SoCs stay equal (8.6)-(8.7)
    assert np.ptp(soc_step(soc, i, 1.0, CAP)) < 1e-15


def test_only_batteries_above_the_others_discharge_eq_8_12():
    soc = np.array([0.9, 0.5, 0.7, 0.8, 0.6])
    # Complete graph, g = 0.2: Delta_i = 0.2 (sum_j SoC_j - 5 SoC_i) = mean(SoC) - SoC_i.
    assert_allclose(consensus_terms(soc, A5, 0.2), [-0.2, 0.2, 0.0, -0.1, 0.1], atol=1e-12)
    i, rest = battery_currents(soc, 10.0, params())
    # Discharging: only batteries 1 and 4 (above the mean), weighted by C_i |Delta_i| (8.11)
    # = 50 x 0.2 and 200 x 0.1, normalised over them: 10 A x (1/3, 2/3). Battery 3 sits at the
    # mean (Delta = 0) and stays out, like those below it.
    assert_allclose(i, [10 / 3, 0.0, 0.0, 20 / 3, 0.0], atol=1e-9)  # 1 nA
    assert rest == 0.0
    # Charging: batteries 2 and 5 (below the mean), 100 x 0.2 and 250 x 0.1: 10 A x (4/9, 5/9).
    i, rest = battery_currents(soc, -10.0, params())
    assert_allclose(i, [0.0, -40 / 9, 0.0, 0.0, -50 / 9], atol=1e-9)
    assert rest == 0.0


def test_empty_and_full_batteries_do_not_act_remark_3():
    soc = np.array([0.0, 0.0, 1.0, 1.0, 0.5])
    i, _ = battery_currents(soc, 5.0, params())
    assert np.all(i[:2] == 0.0)
    i, _ = battery_currents(soc, -5.0, params())
    assert np.all(i[2:4] == 0.0)


def test_saturated_participants_pass_the_rest_on_then_report_it():
    soc = np.array([0.9, 0.5, 0.5, 0.5, 0.5])
    limit = np.full(5, 4.0)
    i, rest = battery_currents(soc, 10.0, params(i_limit=limit))
    # Battery 1 alone qualifies, saturates at 4 A; the 6 A left go to the others by capacity,
    # 6 A x (100, 150, 200, 250) / 700 Ah.
    assert_allclose(i, [4.0, 6 / 7, 9 / 7, 12 / 7, 15 / 7], atol=1e-9)
    assert rest == 0.0
    i, rest = battery_currents(soc, 30.0, params(i_limit=limit))
    assert_allclose(i, 4.0, atol=1e-9)
    assert rest == pytest.approx(10.0, abs=1e-9)  # 30 A asked, 5 x 4 A placed


def test_modes_and_load_sharing_eq_8_9():
    rating = np.array([10.0, 10.0, 5.0])
    avail = np.array([8.0, 8.0, 4.0])
    full = np.ones(5)
    ib, ir, shed, mode, err = dispatch(full, 12.0, avail, params())
    assert mode == MODE_CURTAIL and np.all(ib == 0.0) and err == pytest.approx(-8.0)
    assert_allclose(ir, [4.8, 4.8, 2.4], atol=1e-9)  # (8.9): 12 A x (10, 10, 5) / 25 A
    _, ir, shed, mode, err = dispatch(np.zeros(5), 30.0, avail, params())
    assert mode == MODE_DEFICIT and err == pytest.approx(10.0)
    assert shed == pytest.approx(10.0) and np.all(ir == avail)  # empty batteries: shed 10 A
    ib, ir, _, mode, _ = dispatch(full * 0.5, 20.0, avail, params())
    assert mode == MODE_BALANCED and np.all(ib == 0.0)
    ib, ir, _, mode, _ = dispatch(full * 0.5, 10.0, avail, params())
    # Sources stay in MPPT (20 A), the 10 A surplus charges the equal batteries by capacity.
    assert mode == MODE_CHARGE and np.all(ir == avail)
    assert_allclose(ib, [-2 / 3, -4 / 3, -2.0, -8 / 3, -10 / 3], atol=1e-9)  # 10 A x C_i / 750 Ah
    # Enough available: MPPT. Not enough for load sharing alone: a source capped by what it has
    # (2 A instead of 4.8 A) leaves 2.8 A to the others, by rating 10 : 5.
    assert_allclose(source_currents(15.0, np.array([8.0, 2.0, 5.0]), rating), [8.0, 2.0, 5.0])
    assert_allclose(
        source_currents(12.0, np.array([8.0, 2.0, 5.0]), rating), [20 / 3, 2.0, 10 / 3], atol=1e-9
    )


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
        soc, i_load, avail, params(cap, complete_graph(n), 1.0 / (n - 1), limit)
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
    a = battery_currents(soc, i_error, params(cap, complete_graph(n), g_max, limit))
    b = battery_currents(soc, i_error, params(cap, complete_graph(n), fraction * g_max, limit))
    assert_allclose(a[0], b[0], rtol=1e-12, atol=1e-12)  # 1 pA
    assert_allclose(a[1], b[1], rtol=1e-12, atol=1e-12)
