"""Battery converter model, Eq. (8.15), and its discrete PI current loop (thesis ch. 8, Ex. 3).

The thesis claims k_P = 0.001, k_I = 40, Ts = 1 ms track the current reference in ~5 samples.
These tests show the claim holds for FAST_FILTER (10 uH / 10 uF, K = 25 A/unit duty) and not
for SLOW_FILTER (1 mH / 1 mF), whose loop is unstable above K ~ 10.8 A/unit at full load. The
thesis gives no filter values: both are our choices; the PI gains and Ts are the thesis'.
"""

import dataclasses
import functools
import io
import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.figure import Figure

from mascot.controllers.current_loop import (
    LoopReport,
    check_pi_stability,
    closed_loop_ss,
    loop_analysis,
    max_stable_gain_a,
    simulate_current_loop,
)
from mascot.controllers.pi import THESIS_PI_GAINS, PIGains, pi_step, pi_step_scalar, pi_tf
from mascot.errors import ConfigError
from mascot.models.converter import (
    FAST_FILTER,
    SLOW_FILTER,
    ConverterParams,
    dc_gain_a,
    discrete_converter_ss,
    resonance_hz,
)
from mascot.plots.converter import plot_current_loop

GENERIC = ConverterParams(
    gain_a=7.0, l_h=2e-4, c_f=3e-4, r_load_ohm=5.0, r_l_ohm=0.02, r_c_ohm=0.01
)
TS = THESIS_PI_GAINS.ts


@functools.cache
def _report(name: str) -> LoopReport:
    params = {"fast": FAST_FILTER, "slow": SLOW_FILTER}[name]
    return loop_analysis(params, THESIS_PI_GAINS)


def _with_gain(params: ConverterParams, gain: float) -> ConverterParams:
    return dataclasses.replace(params, gain_a=gain)


def eq_8_15(p: ConverterParams) -> control.TransferFunction:
    """Eq. (8.15) written from its printed coefficients, the reference of the state space:
    G = K / ((1 + r_C C s)(L C s^2 + (L/R + (r_L + r_C) C) s + 1 + r_L/R)), or with the ESR
    term as a zero (K (1 + r_C C s) / (...)) for `esr_zero="numerator"`."""
    second = [p.l_h * p.c_f, p.l_h / p.r_load_ohm + (p.r_l_ohm + p.r_c_ohm) * p.c_f, 1.0]
    second[2] += p.r_l_ohm / p.r_load_ohm
    esr = [p.r_c_ohm * p.c_f, 1.0]
    if p.esr_zero == "numerator":
        return control.tf(np.multiply(esr, p.gain_a), second)
    return control.tf([p.gain_a], np.polymul(esr, second))


# (i) Eq. (8.15) -------------------------------------------------------------------------------


@pytest.mark.parametrize("params", [GENERIC, FAST_FILTER, SLOW_FILTER], ids=str)
def test_dc_gain_and_resonance_agree_with_the_transfer_function(params):
    """`dc_gain_a` and `resonance_hz` (closed forms) against the poles and DC gain of the
    transfer function built from (8.15)."""
    g = eq_8_15(params)
    assert dc_gain_a(params) == pytest.approx(float(control.dcgain(g)), rel=1e-9)
    complex_poles = [p for p in g.poles() if abs(p.imag) > 0]
    assert len(complex_poles) == 2
    # |pole| = undamped natural frequency sqrt(a0 / a2), within 5 % of 1/(2 pi sqrt(LC)) here
    assert abs(complex_poles[0]) / (2.0 * math.pi) == pytest.approx(resonance_hz(params), rel=0.05)


def test_named_filters_resonate_where_documented():
    # a unit slip in L or C (10e-6 written as 1e-6) moves these by sqrt(10)
    assert resonance_hz(FAST_FILTER) == pytest.approx(15_915, rel=1e-3)
    assert resonance_hz(SLOW_FILTER) == pytest.approx(159.15, rel=1e-3)


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"l_h": 0.0}, "ConverterParams.l_h"),
        ({"gain_a": -1.0}, "converter.gain_a"),  # the scenario key
        ({"duty_zero": 1.5}, "ConverterParams.duty_zero"),
        ({"esr_zero": "middle"}, "ConverterParams.esr_zero"),
    ],
)
def test_invalid_params_raise_config_error(change, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        dataclasses.replace(FAST_FILTER, **change)


# (iv) discretisation and time-domain simulation -----------------------------------------------


@pytest.mark.parametrize("esr", ["denominator", "numerator"])
@pytest.mark.parametrize("params", [GENERIC, FAST_FILTER, SLOW_FILTER], ids=str)
def test_discrete_ss_matches_control_c2d(params, esr):
    params = dataclasses.replace(params, esr_zero=esr)
    a, b, c, d = discrete_converter_ss(params, TS)
    for m in (a, b, c, d):
        assert m.dtype == np.float64 and m.flags.c_contiguous
    assert a.shape[0] == (3 if esr == "denominator" else 2)
    assert np.all(d == 0.0)
    t = np.arange(40) * TS
    _, ours = control.step_response(control.ss(a, b, c, d, TS), T=t)
    _, ref = control.step_response(control.c2d(eq_8_15(params), TS, "zoh"), T=t)
    np.testing.assert_allclose(np.squeeze(ours), np.squeeze(ref), rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("name", ["fast", "slow"])
def test_simulation_matches_linear_step_when_unsaturated(name):
    report = _report(name)
    amplitude = 2.0 if name == "fast" else 0.05  # small enough to keep d in (0, 1)
    ref = np.full(report.step_response.size, amplitude)
    currents, duties = simulate_current_loop(report.converter, report.gains, ref, return_duty=True)
    assert np.all((duties > 0.0) & (duties < 1.0))
    np.testing.assert_allclose(currents, amplitude * report.step_response, rtol=1e-9, atol=1e-12)


def test_simulation_saturates_and_does_not_wind_up():
    p = FAST_FILTER
    ref = np.zeros(300)
    ref[:150] = 30.0  # needs d - d0 = 1.2 > 0.5: saturates
    currents, duties = simulate_current_loop(p, THESIS_PI_GAINS, ref, return_duty=True)
    assert np.all((duties >= 0.0) & (duties <= 1.0))
    assert duties[10:150].max() == 1.0
    i_max = dc_gain_a(p) * (1.0 - p.duty_zero)
    assert currents[100:150] == pytest.approx(i_max, rel=1e-6)
    # conditional integration: back to zero current within the 5-sample claim
    assert np.all(np.abs(currents[155:]) < 0.02 * i_max)


def test_pi_tf_and_pi_step_are_the_same_discretisation():
    wide = PIGains(u_min=-1e9, u_max=1e9)
    errors = np.random.default_rng(0).normal(size=50)
    state, us = 0.0, []
    for e in errors:
        u, state = pi_step(state, e, wide)
        us.append(u)
    t = np.arange(errors.size) * wide.ts
    _, expected = control.forced_response(pi_tf(wide), T=t, U=errors)
    np.testing.assert_allclose(us, np.squeeze(expected), rtol=1e-10, atol=1e-12)


def test_pi_step_saturation_and_conditional_integration():
    g = THESIS_PI_GAINS
    u, s = pi_step(0.99, 10.0, g)  # pushes up through u_max: integrator frozen
    assert (u, s) == (1.0, 0.99)
    u, s = pi_step(0.99, -1.0, g)  # error brings it back: integrates
    assert s == pytest.approx(0.99 - g.ki * g.ts)
    assert u == pytest.approx(s - g.kp)
    u, s = pi_step(0.01, -10.0, g)
    assert (u, s) == (0.0, 0.01)
    u, s = pi_step(0.98, 1.0, g)  # would overshoot u_max: integrates only up to the limit
    assert u == 1.0 and s == pytest.approx(1.0 - g.kp)
    u, s = pi_step(0.5, 1.0, g)  # unsaturated: plain backward Euler
    assert s == pytest.approx(0.5 + g.ki * g.ts) and u == pytest.approx(s + g.kp)


# (ii) the thesis' claim with FAST_FILTER ------------------------------------------------------


def test_fast_filter_tracks_step_within_5_samples():
    r = _report("fast")
    assert r.stable and r.spectral_radius < 0.2
    assert r.final_value == pytest.approx(1.0, abs=1e-12)
    assert r.settling_samples is not None and r.settling_samples <= 5
    assert r.settling_samples == 3
    assert np.all(np.abs(r.step_response[5:] - 1.0) <= 0.02)
    # margins: gain margin > 1.5 (3.5 dB), phase margin > 45 deg
    assert r.gain_margin == pytest.approx(1.913, abs=0.01)
    assert r.gain_margin_db > 3.5
    assert r.phase_margin_deg == pytest.approx(60.9, abs=0.5)
    assert r.phase_crossover_hz == pytest.approx(500.0, rel=1e-6)  # at Nyquist, z = -1
    assert r.max_stable_gain_a == pytest.approx(47.8, abs=0.1)


@pytest.mark.parametrize("name", ["fast", "slow"])
def test_margins_agree_with_frequency_response(name):
    r = _report(name)
    ol = r.open_loop
    # |L| = 1 at the gain crossover, with phase -180 + PM
    z_c = np.exp(2j * math.pi * r.crossover_hz * TS)
    l_c = complex(ol(z_c))
    assert abs(l_c) == pytest.approx(1.0, rel=1e-6)
    phase = math.degrees(math.atan2(l_c.imag, l_c.real))
    assert (phase - (r.phase_margin_deg - 180.0) + 180.0) % 360.0 - 180.0 == pytest.approx(
        0.0, abs=1e-4
    )
    # L = -1/GM at the phase crossover (where the root locus leaves the unit circle)
    l_p = complex(ol(np.exp(2j * math.pi * r.phase_crossover_hz * TS)))
    assert l_p.real == pytest.approx(-1.0 / r.gain_margin, rel=1e-5)
    assert abs(l_p.imag) < 1e-5
    assert r.gain_margin * r.converter.gain_a == pytest.approx(r.max_stable_gain_a, rel=1e-12)


def test_gain_margin_matches_control_margin_on_slow_filter():
    r = _report("slow")
    gm, pm, _, _ = control.margin(r.open_loop)
    assert gm == pytest.approx(r.gain_margin, rel=1e-6)
    assert pm == pytest.approx(r.phase_margin_deg, abs=1e-3)


def test_fast_filter_passes_check():
    assert check_pi_stability(FAST_FILTER, THESIS_PI_GAINS).stable


# (iii) the slow 1 mH / 1 mF filter -----------------------------------------------------------


def test_slow_filter_is_unstable_with_the_claimed_gain():
    r = _report("slow")
    assert not r.stable and r.spectral_radius == pytest.approx(1.19, abs=0.01)
    assert r.settling_samples is None and math.isnan(r.final_value)
    assert r.gain_margin == pytest.approx(0.432, abs=0.005) and r.gain_margin_db < 0
    assert r.phase_margin_deg < 0
    # the unstable poles oscillate near the LC resonance
    assert r.phase_crossover_hz == pytest.approx(r.resonance_hz, rel=0.05)


def test_slow_filter_max_stable_gain():
    # At full load (R = 2.4 ohm) the loop tolerates K < 10.8 A/unit; the brief's "~4 A/unit" is
    # reached only with lighter loads, which damp the 159 Hz resonance less.
    k_max = max_stable_gain_a(SLOW_FILTER, THESIS_PI_GAINS)
    assert 9.5 < k_max < 12.0
    assert _report("slow").max_stable_gain_a == pytest.approx(k_max, rel=1e-12)
    a_lo, _, _ = closed_loop_ss(SLOW_FILTER, THESIS_PI_GAINS, gain_a=0.999 * k_max)
    a_hi, _, _ = closed_loop_ss(SLOW_FILTER, THESIS_PI_GAINS, gain_a=1.001 * k_max)
    assert np.max(np.abs(np.linalg.eigvals(a_lo))) < 1.0 < np.max(np.abs(np.linalg.eigvals(a_hi)))
    by_load = [
        max_stable_gain_a(dataclasses.replace(SLOW_FILTER, r_load_ohm=r), THESIS_PI_GAINS)
        for r in (2.4, 4.8, 24.0, 1e6)
    ]
    assert all(x > y for x, y in zip(by_load, by_load[1:], strict=False))
    assert 3.0 < by_load[1] < 6.0
    assert by_load[-1] < 1.0


def test_slow_filter_never_meets_the_5_sample_claim():
    k_max = _report("slow").max_stable_gain_a
    settling = [
        loop_analysis(_with_gain(SLOW_FILTER, k), THESIS_PI_GAINS).settling_samples
        for k in np.linspace(0.05, 0.95, 19) * k_max
    ]
    assert all(s is not None and s > 15 for s in settling)


@pytest.mark.parametrize("factor", [1.2, 25.0 / 10.79])
def test_check_pi_stability_raises_above_max_gain(factor):
    params = _with_gain(SLOW_FILTER, factor * _report("slow").max_stable_gain_a)
    with pytest.raises(ConfigError) as info:
        check_pi_stability(params, THESIS_PI_GAINS)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith("converter.ki: ")
    for part in ("k_P=0.001", "k_I=40", "gain margin", "max stable plant gain", "converter.gain_a"):
        assert part in msg


def test_check_pi_stability_passes_below_max_gain():
    params = _with_gain(SLOW_FILTER, 0.8 * _report("slow").max_stable_gain_a)
    assert check_pi_stability(params, THESIS_PI_GAINS).stable


# (v) property: integral action gives zero steady-state error ----------------------------------


@settings(max_examples=40, deadline=None)
@given(
    name=st.sampled_from(["fast", "slow"]),
    fraction=st.floats(min_value=0.01, max_value=0.99),
)
def test_stable_below_max_gain_with_zero_steady_state_error(name, fraction):
    base = _report(name)
    gain = fraction * base.max_stable_gain_a
    a_cl, b_cl, c_cl = closed_loop_ss(base.converter, base.gains, gain_a=gain)
    assert np.max(np.abs(np.linalg.eigvals(a_cl))) < 1.0
    dc = (c_cl @ np.linalg.solve(np.eye(a_cl.shape[0]) - a_cl, b_cl))[0, 0]
    assert dc == pytest.approx(1.0, abs=1e-9)


@settings(max_examples=15, deadline=None)
@given(fraction=st.floats(min_value=0.3, max_value=0.9), amplitude=st.floats(-5.0, 5.0))
def test_simulated_step_has_zero_steady_state_error(fraction, amplitude):
    params = _with_gain(FAST_FILTER, fraction * _report("fast").max_stable_gain_a)
    currents = simulate_current_loop(params, THESIS_PI_GAINS, np.full(200, amplitude))
    assert currents[-1] == pytest.approx(amplitude, abs=1e-6)


# (vi) numba ----------------------------------------------------------------------------------


def test_pi_step_scalar_compiles_with_numba_and_matches():
    numba = pytest.importorskip("numba")
    jitted = numba.njit(pi_step_scalar)
    g = THESIS_PI_GAINS
    args = (g.kp, g.ki, g.ts, g.u_min, g.u_max)
    rng = np.random.default_rng(1)
    cases = [(0.5, 0.0), (0.99, 10.0), (0.99, -1.0), (0.01, -10.0), (0.0, 0.0)]
    states, errors = rng.uniform(-0.2, 1.2, 50), rng.normal(0.0, 5.0, 50)
    cases += [(float(s), float(e)) for s, e in zip(states, errors, strict=True)]
    for state, error in cases:
        assert jitted(state, error, *args) == pi_step_scalar(state, error, *args)


# plot ----------------------------------------------------------------------------------------


def test_plot_current_loop_builds_a_figure():
    fig = plot_current_loop(_report("fast"), _report("slow"))
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 4
    legend_text = " ".join(t.get_text() for ax in fig.axes for t in ax.get_legend().get_texts())
    assert "3 samples" in legend_text and "UNSTABLE" in legend_text and "GM = 1.91" in legend_text
    fig.savefig(io.BytesIO(), format="png", dpi=40)
