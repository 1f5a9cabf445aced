"""`mascot reproduce ch8`: Examples 1-3 of the microgrid, the converter current loop and the
bus-voltage loop (Figs. 8.1.2-8.1.9)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from mascot.specs.study import Reproduction, Run

__all__ = ["CH8", "ch8_runs", "ch8_summary", "render_ch8"]

EXAMPLE_KEYS = (
    ("consensus_time_s", "consensus time (s)"),
    ("soc_spread_final", "final SoC spread"),
    ("circulating_current_events", "circulating-current samples"),
    ("unserved_energy_wh", "unserved energy (Wh)"),
    ("curtailed_energy_wh", "curtailed energy (Wh)"),
    ("bus_voltage_max_dev_v", "max V_bus deviation (V)"),
    ("charge_balance_error_ah", "charge balance error (Ah)"),
)


def ch8_runs(*, quick: bool = False) -> list[Run]:
    """Examples 1-3; Example 1 again with the voltage-regulation loop; Examples 1 and 3 with
    the sensor model (what DC-bus signalling reads: 12-bit readings, noise, offsets); and,
    except with --quick, Example 1's whole day at converter level (Ts = 1 ms, ~2 min)."""
    full_day = [] if quick else [Run("fullday_converter", "ch8_fullday_converter")]
    return full_day + [
        Run("example1", "ch8_example1_day", keep_folder=True),
        Run("example1_voltage_regulation", "ch8_example1_day",
            ("voltage_regulation.enabled=true",), keep_folder=True),
        Run("example2", "ch8_example2_mode4", keep_folder=True),
        Run("example3", "ch8_example3_converter", keep_folder=True),
        Run("example1_sensors", "ch8_example1_day", ("sensors.enabled=true",), keep_folder=True),
        Run("example3_sensors", "ch8_example3_converter", ("sensors.enabled=true",),
            keep_folder=True),
    ]  # fmt: skip


def _loop(report) -> dict:
    return {
        "resonance_hz": report.resonance_hz,
        "stable": bool(report.stable),
        "settling_samples": report.settling_samples,
        "gain_margin": report.gain_margin,
        "phase_margin_deg": report.phase_margin_deg,
        "max_stable_gain_a": report.max_stable_gain_a,
    }


def ch8_summary(results: dict[str, dict], out_dir: Path) -> dict:
    """The examples' metrics, the current-loop designs, and the bus-voltage figure."""
    from mascot.controllers.current_loop import loop_analysis
    from mascot.controllers.pi import THESIS_PI_GAINS
    from mascot.models.converter import FAST_FILTER, SLOW_FILTER
    from mascot.systems.microgrid.plots import plot_bus_voltage
    from mascot.systems.microgrid.result import MicrogridResult

    examples = {
        run: {
            **{key: m[key] for key, _ in EXAMPLE_KEYS},
            "time_in_mode_s": m["time_in_mode_s"],
            "load_estimate_error_p95_a": m["load_estimate_error_a"]["p95"],
        }
        for run, m in results.items()
    }
    loops = {
        "fast: 10 uH / 10 uF, K = 25": _loop(loop_analysis(FAST_FILTER, THESIS_PI_GAINS)),
        "slow: 1 mH / 1 mF, K = 25": _loop(loop_analysis(SLOW_FILTER, THESIS_PI_GAINS)),
        "slow: 1 mH / 1 mF, K = 4": _loop(
            loop_analysis(replace(SLOW_FILTER, gain_a=4.0), THESIS_PI_GAINS)
        ),
    }
    without = MicrogridResult.read(out_dir / "example1" / "trace.npz")
    with_loop = MicrogridResult.read(out_dir / "example1_voltage_regulation" / "trace.npz")
    plot_bus_voltage(without, other=with_loop).savefig(
        out_dir / "bus_voltage_comparison.png", dpi=130
    )
    return {"examples": examples, "current_loop": loops}


def _number(v) -> str:
    """A table cell: "never" for a time that never came, every integer digit from 1000 up."""
    if v is None:
        return "never"
    return f"{v:,.0f}" if abs(v) >= 1000 else f"{v:.4g}"


def render_ch8(s: dict) -> dict[str, str]:
    """Markdown blocks of the ch. 8 study, from its summary alone."""
    ex = s["examples"]
    runs = [r for r in ex if r != "fullday_converter"]
    table = ["| metric | " + " | ".join(runs) + " |", "| --- |" + " --- |" * len(runs)]
    for key, label in EXAMPLE_KEYS:
        table.append(f"| {label} | " + " | ".join(_number(ex[r][key]) for r in runs) + " |")
    for mode in range(1, 5):
        cells = [_number(ex[r]["time_in_mode_s"][f"mode_{mode}"]) for r in runs]
        table.append(f"| time in mode {mode} (s) | " + " | ".join(cells) + " |")
    cells = [_number(ex[r]["load_estimate_error_p95_a"]) for r in runs]
    table.append("| load estimate error, p95 (A) | " + " | ".join(cells) + " |")
    loop = [
        "Current loop with the thesis' PI (k_P = 0.001, k_I = 40, Ts = 1 ms); both filters are "
        "our choice (the thesis gives no values):",
        "",
        "| converter | resonance (Hz) | stable | settling (samples, 2 %) | gain margin | "
        "phase margin (deg) | max stable K (A/unit) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for label, r in s["current_loop"].items():
        settle = "-" if r["settling_samples"] is None else str(r["settling_samples"])
        loop.append(
            f"| {label} | {r['resonance_hz']:.0f} | {r['stable']} | {settle} | "
            f"{r['gain_margin']:.2f} | {r['phase_margin_deg']:.1f} | {r['max_stable_gain_a']:.1f} |"
        )
    bus = [
        f"Example 1's bus: max deviation from 48 V without the voltage loop "
        f"{ex['example1']['bus_voltage_max_dev_v']:.3f} V; with it (tau = 5 s) "
        f"{ex['example1_voltage_regulation']['bus_voltage_max_dev_v']:.3f} V.",
    ]
    e1, s1 = ex["example1"], ex["example1_sensors"]
    e3, s3 = ex["example3"], ex["example3_sensors"]
    sensors = [
        "With the sensor model (12 bits, noise, offsets; the voltage loop on, as it must be with "
        "offsets), Example 1 (ideal converters, dT = 1 s) reaches consensus at "
        f"{_number(s1['consensus_time_s'])} s (exact readings: "
        f"{_number(e1['consensus_time_s'])} s) "
        f"with {s1['circulating_current_events']} circulating-current samples; the load estimate "
        f"is off by {s1['load_estimate_error_p95_a']:.3f} A (p95), and the bus, which holds "
        f"that error for a whole step, deviates by up to {s1['bus_voltage_max_dev_v']:.2f} V. At "
        f"converter level (Example 3, Ts = 1 ms) the same sensors give a p95 error of "
        f"{s3['load_estimate_error_p95_a']:.3f} A, {s3['circulating_current_events']} circulating "
        f"samples and a bus within {s3['bus_voltage_max_dev_v']:.2f} V "
        f"({e3['bus_voltage_max_dev_v']:.2f} V with exact readings).",
    ]
    blocks = {
        "examples": "\n".join(table),
        "current_loop": "\n".join(loop),
        "bus": "\n".join(bus),
        "sensors": "\n".join(sensors),
    }
    if "fullday_converter" in ex:
        f = ex["fullday_converter"]
        blocks["fullday"] = (
            f"Example 1's day at converter level (86.4 M samples per battery at 1 ms): consensus "
            f"at {_number(f['consensus_time_s'])} s (ideal converters: "
            f"{_number(e1['consensus_time_s'])} s), {f['circulating_current_events']} "
            f"circulating-current samples, bus within {f['bus_voltage_max_dev_v']:.2f} V of 48 V."
        )
    return blocks


CH8 = Reproduction(
    title="Thesis ch. 8 reproduced (`mascot reproduce ch8`)",
    runs=ch8_runs,
    summarise=ch8_summary,
    render=render_ch8,
    figures=("bus_voltage_comparison.png", "example3/current_loop.png"),
    docs_figures={
        "bus_voltage_comparison.png": "ch8_bus_voltage.png",
        "example3/current_loop.png": "ch8_current_loop.png",
        "example1/soc.png": "ch8_example1_soc.png",
        "example2/res_currents.png": "ch8_example2_res.png",
    },
)
