"""Figure of the battery-converter current loop (thesis ch. 8, §8.1.4, Example 3).

Compares a design meeting the thesis' "tracks the reference in 5 samples" claim with a slow
1 mH / 1 mF filter, from two `mascot.controllers.current_loop.LoopReport`s
(`plot_current_loop`), or a converter-plant run's loop with the slow filter
(`plot_run_current_loop`, from the result alone). Both filters are our choices (the thesis
gives no values for (8.15)); the PI gains and Ts are the thesis'. Built without pyplot.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from mascot.controllers.current_loop import LoopReport

__all__ = ["plot_current_loop"]

_FAST_COLOR = "tab:blue"
_SLOW_COLOR = "tab:red"
_STEP_YLIM = (-0.6, 2.2)
_CLAIM_SAMPLES = 5


def _si(value: float, unit: str) -> str:
    """'10 µH', '1 mF' for a value in SI units."""
    for factor, prefix in ((1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n")):
        if abs(value) >= factor * 0.9999:
            return f"{value / factor:.3g} {prefix}{unit}"
    return f"{value:.3g} {unit}"


def _hz(value: float) -> str:
    return f"{value / 1e3:.3g} kHz" if value >= 1e3 else f"{value:.3g} Hz"


def _design(report: LoopReport) -> str:
    p = report.converter
    return (
        f"L = {_si(p.l_h, 'H')}, C = {_si(p.c_f, 'F')} (f_LC = {_hz(report.resonance_hz)}), "
        f"K = {p.gain_a:g} A/unit"
    )


def _outcome(report: LoopReport) -> str:
    if not report.stable:
        return f"UNSTABLE, max|z| = {report.spectral_radius:.3g}"
    if report.settling_samples is None:
        return f"stable, max|z| = {report.spectral_radius:.3g}, not settled"
    return f"settles to 2 % in {report.settling_samples} samples"


def _margins(report: LoopReport) -> str:
    return (
        f"GM = {report.gain_margin:.2f} ({report.gain_margin_db:+.1f} dB), "
        f"PM = {report.phase_margin_deg:.1f}°"
    )


def _step_panel(ax: Axes, reports: list[tuple[LoopReport, str, str]]) -> None:
    ax.axhspan(0.98, 1.02, color="0.8", alpha=0.6, label="±2 % band")
    ax.axvline(_CLAIM_SAMPLES, color="k", ls="--", lw=1, label="thesis claim: 5 samples")
    for report, color, name in reports:
        y = report.step_response
        k = np.arange(y.size)
        ax.plot(
            k,
            np.clip(y, *_STEP_YLIM),
            "o-",
            ms=3.5,
            color=color,
            label=f"{name}: {_outcome(report)}",
        )
        out = np.flatnonzero((y < _STEP_YLIM[0]) | (y > _STEP_YLIM[1]))
        if out.size:
            ax.plot(k[out], np.clip(y[out], *_STEP_YLIM), "^", color=color, ms=7, mfc="none")
            ax.text(
                0.3,
                0.86,
                f"{name} diverges: |i| reaches {np.max(np.abs(y)):.3g} A per A by k = {k[-1]}\n"
                "(open triangles: values clipped at the axes)",
                transform=ax.transAxes,
                color=color,
                fontsize=8,
                bbox={"boxstyle": "round", "fc": "white", "ec": color, "alpha": 0.9},
            )
    ax.set_ylim(*_STEP_YLIM)
    ax.set_xlim(-0.5, reports[0][0].step_response.size - 0.5)
    ax.set_xlabel("sample k (Ts = 1 ms)")
    ax.set_ylabel("battery current i[k] / step in i_ref")
    ax.set_title("(a) Closed-loop unit-step response (linear, unsaturated)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7.5, loc="lower right")


def _pole_panel(ax: Axes, reports: list[tuple[LoopReport, str, str]]) -> None:
    theta = np.linspace(0.0, 2.0 * math.pi, 400)
    ax.plot(np.cos(theta), np.sin(theta), color="k", lw=1, label="unit circle")
    for report, color, name in reports:
        p = report.poles
        near_zero = int(np.sum(np.abs(p) < 1e-3))
        extra = f", {near_zero} at z ≈ 0" if near_zero else ""
        ax.plot(
            p.real,
            p.imag,
            "x",
            color=color,
            ms=9,
            mew=2,
            label=f"{name}: max|z| = {report.spectral_radius:.3g}{extra}",
        )
    ax.axhline(0, color="0.6", lw=0.5)
    ax.axvline(0, color="0.6", lw=0.5)
    ax.set_aspect("equal")
    ax.set_xlim(-1.45, 1.45)
    ax.set_ylim(-1.45, 1.45)
    ax.set_xlabel("Re z")
    ax.set_ylabel("Im z")
    ax.set_title("(b) Closed-loop poles (stable iff inside the unit circle)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7.5, loc="lower left")


def _bode_panels(ax_mag: Axes, ax_ph: Axes, reports: list[tuple[LoopReport, str, str]]) -> None:
    ts = reports[0][0].gains.ts
    nyquist = 0.5 / ts
    f = np.logspace(-1.0, math.log10(nyquist), 1500)
    z = np.exp(2j * math.pi * f * ts)
    for report, color, name in reports:
        resp = np.asarray(report.open_loop(z), dtype=complex).ravel()
        mag_db = 20.0 * np.log10(np.abs(resp))
        phase = np.degrees(np.unwrap(np.angle(resp)))
        ax_mag.semilogx(f, mag_db, color=color, label=f"{name}: {_margins(report)}")
        ax_ph.semilogx(f, phase, color=color, label=name)
        fc = report.crossover_hz
        if math.isfinite(fc):
            ph_c = float(np.interp(fc, f, phase))
            ax_mag.plot(fc, 0.0, "o", color=color)
            ax_ph.plot(fc, ph_c, "o", color=color)
            ax_ph.annotate(
                f"PM = {report.phase_margin_deg:.1f}° @ {_hz(fc)}",
                xy=(fc, ph_c),
                xytext=(-150, 18 if report.stable else -28),
                textcoords="offset points",
                color=color,
                fontsize=8,
                arrowprops={"arrowstyle": "->", "color": color},
            )
        fp = report.phase_crossover_hz
        if math.isfinite(fp):
            m_p = float(np.interp(fp, f, mag_db))
            ax_mag.annotate(
                "",
                xy=(fp, 0.0),
                xytext=(fp, m_p),
                arrowprops={"arrowstyle": "<->", "color": color},
            )
            ax_mag.annotate(
                f"GM = {report.gain_margin:.2f} ({report.gain_margin_db:+.1f} dB)\n@ {_hz(fp)}"
                + (" (Nyquist)" if fp > 0.999 * nyquist else ""),
                xy=(fp, m_p),
                xytext=(-120, -40 if report.stable else 30),
                textcoords="offset points",
                color=color,
                fontsize=8,
                arrowprops={"arrowstyle": "->", "color": color},
            )
            ax_ph.plot(fp, -180.0, "s", color=color, mfc="none")
        if report.resonance_hz < nyquist:
            for ax in (ax_mag, ax_ph):
                ax.axvline(report.resonance_hz, color=color, ls=":", lw=1)
            ax_mag.text(
                report.resonance_hz,
                ax_mag.get_ylim()[0],
                f" f_LC = {_hz(report.resonance_hz)}",
                color=color,
                fontsize=7,
                rotation=90,
                va="bottom",
            )
    ax_mag.axhline(0.0, color="k", lw=0.8)
    ax_ph.axhline(-180.0, color="k", lw=0.8, ls="--", label="-180°")
    for ax in (ax_mag, ax_ph):
        ax.set_xlim(f[0], nyquist)
        ax.set_xlabel(f"frequency (Hz), up to Nyquist {_hz(nyquist)}")
        ax.grid(alpha=0.3, which="both")
    ax_mag.set_ylabel("|C(z) G_d(z)| (dB)")
    ax_ph.set_ylabel("phase of C(z) G_d(z) (deg)")
    ax_mag.set_title("(c) Open-loop magnitude: gain margin at the phase crossover")
    ax_ph.set_title("(d) Open-loop phase: phase margin at the gain crossover")
    ax_mag.legend(fontsize=7.5, loc="upper right")
    ax_ph.legend(fontsize=7.5, loc="lower left")


def plot_current_loop(fast_report: LoopReport, slow_report: LoopReport) -> Figure:
    """Step responses, closed-loop poles and open-loop Bode of two current-loop designs.

    (a) unit-step responses over 30 samples with the 5-sample claim and the 2 % band;
    (b) closed-loop poles and the unit circle; (c, d) Bode magnitude and phase of C(z) G_d(z)
    up to the Nyquist frequency with the gain and phase margins marked. Legends carry the
    numbers (settling samples, margins, spectral radius).
    """
    reports = [
        (fast_report, _FAST_COLOR, "fast filter"),
        (slow_report, _SLOW_COLOR, "slow filter"),
    ]
    g = fast_report.gains
    fig = Figure(figsize=(13, 9.5), layout="constrained")
    axes = fig.subplots(2, 2)
    _step_panel(axes[0, 0], reports)
    _pole_panel(axes[0, 1], reports)
    _bode_panels(axes[1, 0], axes[1, 1], reports)
    fig.suptitle(
        f"Battery converter current loop, Eq. (8.15) with the thesis' PI k_P = {g.kp:g}, "
        f"k_I = {g.ki:g}, Ts = {g.ts * 1e3:g} ms\nfilters (ours; the thesis gives none): "
        f"fast: {_design(fast_report)}   |   slow: {_design(slow_report)}",
        fontsize=10,
    )
    return fig
