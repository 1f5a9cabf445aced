"""`mascot reproduce ch5`: the online coverage planner's claims (Sec. 5.4, 5.6, 5.7) over
bandwidth seeds, the boustrophedon baseline (same swarm, three altitude policies) beside it,
and the sensitivity of
the mission to four weights (Figs. 5.4.4, 5.6.1-5.6.5, 5.7.1-5.7.4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mascot.specs.study import (
    Reproduction,
    Run,
    loss_runs,
    loss_summary,
    loss_table,
    seed_runs,
    stat,
)

__all__ = ["CH5", "ch5_runs", "ch5_summary", "render_ch5"]

SIZES = (3, 4, 6, 8, 10)
SHAPES = {"triangle": "ch5_triangle_n6", "pentagon": "ch5_pentagon_n8"}
PROFILES = {"diagonal": "ch5_diagonal_n6", "horizontal": "ch5_horizontal_n6"}
# The baseline beside the online planner on the same scenario: label -> (the online run,
# its scenario); the baseline's runs are "baseline_<policy>_<online run without its seed>",
# one per altitude policy of `POLICIES` (`planner.baseline_altitude`; "lane" alone with --quick).
VERSUS = {
    "rectangle, N = 6": ("rect_n6_seed0", "ch5_rect_n6"),
    "triangle, N = 6": ("triangle_seed0", "ch5_triangle_n6"),
    "pentagon, N = 8": ("pentagon_seed0", "ch5_pentagon_n8"),
    "diagonal profile, N = 6": ("diagonal", "ch5_diagonal_n6"),
    "horizontal profile, N = 6": ("horizontal", "ch5_horizontal_n6"),
}
# Sec. 5.7: each weight varied with the others at the thesis' Optuna optimum
# (`tuning.THESIS_OPTIMUM`), N = 3, 800 s cap.
SENSITIVITY = {
    "w_du": (0.0001, 0.001, 0.005, 0.02, 0.1),
    "w_u": (0.001, 0.01, 0.1, 0.4, 1.0, 2.0),
    "w_z": (0.5, 1.0, 2.0, 5.0, 10.0),
    "w_l": (0.5, 1.5, 3.0, 6.0, 9.0),
}
CAP_S = 800.0
# What the thesis says each sensitivity shows (Sec. 5.7.2-5.7.5), printed beside the measured rows.
THESIS_SAYS = {
    "w_du": "coverage barely changes; the optimum (0.005) is > 20 s faster than the other values, "
    "higher values shorter still but with more effort and longer paths",
    "w_u": "above 0.4 the agents stop or crawl: the 800 s cap, very low coverage, short paths; "
    "below 0.4 about unchanged, effort and path slightly up",
    "w_z": "negligible effect on every metric (the vertical speed is limited)",
    "w_l": "the optimum (3) gives the shortest mission and practically full coverage, with the "
    "control effort at its peak",
}
POLICIES = ("lane", "mean", "z_min")
KEEP = ("rect_n3_seed0", "rect_n10_seed0", "triangle_seed0", "pentagon_seed0", "diagonal",
        "horizontal", "baseline_lane_rect_n6", "baseline_lane_horizontal")  # fmt: skip
MIN_COVERAGE_PCT = 97.0  # the issue's claim of full coverage with rare small holes


def _baseline(online: str, policy: str) -> str:
    return f"baseline_{policy}_{online.rsplit('_seed', 1)[0]}"


def _baseline_sets(policy: str) -> tuple[str, ...]:
    return ("planner.kind=boustrophedon", f'planner.baseline_altitude="{policy}"')


def _rect_n3_weights():
    """The NMPC weights of the shipped rectangle N = 3 scenario."""
    from mascot.scenarios.files import EXPERIMENTS_DIR
    from mascot.scenarios.loading import load_as
    from mascot.systems.online_planner.schema import OnlineCoverageScenario

    return load_as(OnlineCoverageScenario, EXPERIMENTS_DIR / "ch5_rect_n3.toml").nmpc.weights


def _sensitivity_sets(weight: str, value: float | None) -> tuple[str, ...]:
    """The rectangle N = 3 with every shared weight at the thesis' optimum but `weight` at
    `value` (at the optimum too when None: the centre run)."""
    from mascot.systems.online_planner.tuning import THESIS_OPTIMUM, weight_overrides

    at = dict(THESIS_OPTIMUM) | ({weight: value} if value is not None else {})
    return (f"simulation.max_time_s={CAP_S}", *weight_overrides(at, _rect_n3_weights()))


def ch5_runs(*, quick: bool = False) -> list[Run]:
    """Rectangle missions for every N, the triangle and the pentagon over seeds 0..4 (seed 0
    with --quick, and N in {3, 6}); the two step profiles; the baseline on five of them (its
    lane altitude only with --quick); the
    sensitivity sweeps (two values of each weight with --quick); beyond the thesis, the
    rectangle N = 6 at every channel loss of `LOSSES`."""
    seeds = range(1 if quick else 5)
    sizes = (3, 6) if quick else SIZES
    keep = set(KEEP)
    runs = [
        Run(f"rect_n{n}_seed{s}", f"ch5_rect_n{n}", (f"seed={s}",),
            keep_folder=f"rect_n{n}_seed{s}" in keep)
        for n in sizes for s in seeds
    ]  # fmt: skip
    runs += [
        Run(f"{shape}_seed{s}", stem, (f"seed={s}",), keep_folder=f"{shape}_seed{s}" in keep)
        for shape, stem in SHAPES.items() for s in seeds
    ]  # fmt: skip
    runs += [Run(name, stem, keep_folder=True) for name, stem in PROFILES.items()]
    runs += [
        Run(_baseline(online, policy), stem, _baseline_sets(policy),
            keep_folder=_baseline(online, policy) in keep)
        for online, stem in VERSUS.values() for policy in POLICIES[: 1 if quick else None]
    ]  # fmt: skip
    runs.append(Run("sensitivity_base", "ch5_rect_n3", _sensitivity_sets("w_u", None)))
    for weight, values in SENSITIVITY.items():
        for v in values[1:3] if quick else values:
            runs.append(Run(f"sensitivity_{weight}_{v:g}", "ch5_rect_n3",
                            _sensitivity_sets(weight, v)))  # fmt: skip
    return runs + loss_runs("ch5_rect_n6", seeds)


def _mission(m: dict) -> dict:
    return {
        "coverage_pct": m["coverage_pct"],
        "mission_time_s": m["mission_time_s"],
        "mission_complete": m["mission_complete"],
        "holes": m["uncovered_spots"]["count"],
        "holes_m2": m["uncovered_spots"]["area_m2"],
        "turns": m["turns"],
        "time_in_recovery_s": m["time_in_recovery_s"],
        "min_distance_m": m["min_distance_m"],
        "path_length_m": m["path_length_m"]["total"],
        "control_effort": m["control_effort"],
        "above_supported": float(np.mean(m["above_supported_altitude_fraction"])),
        "gsd_cm": m["ground_sample_distance_cm"]["mean"],
        "toward_reference": m["altitude_toward_reference_fraction"],
        "swath_width_m": m["swath_width_m"],
    }


def _seeds(results: dict, prefix: str) -> dict[str, list]:
    """`_mission`'s numbers of every seed of `prefix`, key -> list over seeds."""
    missions = [_mission(m) for m in seed_runs(results, prefix)]
    return {k: [x[k] for x in missions] for k in missions[0]}


def _curve(results: dict, prefix: str, grid: np.ndarray) -> list[float]:
    """The mean coverage-vs-time curve over seeds on `grid` (s); a finished mission holds its
    final coverage."""
    curves = []
    for m in seed_runs(results, prefix):
        series = m["coverage_series"]
        curves.append(np.interp(grid, series["time_s"], series["coverage_pct"]))
    return np.mean(curves, axis=0).tolist()


def ch5_summary(results: dict[str, dict], out_dir: Path) -> dict:
    """The study's numbers, and Fig. 5.4.4 and the sensitivity panels."""
    from mascot.plots.files import save_figures
    from mascot.systems.online_planner.sensitivity import panel_values, plot_sensitivity
    from mascot.systems.online_planner.study_plots import plot_coverage_curves
    from mascot.systems.online_planner.tuning import THESIS_OPTIMUM

    loss = loss_summary(results, ("coverage_pct", "mission_time_s"))
    results = {k: m for k, m in results.items() if not k.startswith("loss")}  # the thesis' runs
    sizes = [n for n in SIZES if f"rect_n{n}_seed0" in results]
    longest = max(m["mission_time_s"] for n in sizes for m in seed_runs(results, f"rect_n{n}"))
    grid = np.arange(0.0, longest + 10.0, 5.0)  # s, the curves' common time axis
    rect = {str(n): _seeds(results, f"rect_n{n}") for n in sizes}
    curves = {str(n): _curve(results, f"rect_n{n}", grid) for n in sizes}
    shapes = {name: _seeds(results, name) for name in SHAPES}
    profiles = {name: _mission(results[name]) for name in PROFILES}
    versus = {
        label: {"online": _mission(results[online])} | {
            f"baseline_{policy}": _mission(results[_baseline(online, policy)])
            for policy in POLICIES if _baseline(online, policy) in results
        }
        for label, (online, _) in VERSUS.items()
    }  # fmt: skip
    sensitivity = {}
    for weight, values in SENSITIVITY.items():
        rows = [{"value": v, **panel_values(results[f"sensitivity_{weight}_{v:g}"])}
                for v in values if f"sensitivity_{weight}_{v:g}" in results]  # fmt: skip
        sensitivity[weight] = {
            "rows": rows,
            "scenario": {
                "values": [THESIS_OPTIMUM[weight]],
                **panel_values(results["sensitivity_base"]),
            },  # fmt: skip
        }
    figures = {
        "coverage_vs_time.png": lambda: plot_coverage_curves(grid, curves, len(
            rect[str(sizes[0])]["coverage_pct"])),
        **{
            f"sensitivity_{w}.png": (lambda w=w: plot_sensitivity(
                w, sensitivity[w]["rows"], sensitivity[w]["scenario"], max_time_s=CAP_S,
                title=f"Sensitivity to {w}, N = 3, rectangle, the others at the thesis' "
                "optimum (Sec. 5.7)"))
            for w in SENSITIVITY
        },
    }  # fmt: skip
    save_figures(figures, out_dir)
    every = [m for m in results.values() if m.get("min_distance_m") is not None]
    return {
        "seeds": len(rect[str(sizes[0])]["coverage_pct"]),
        "sizes": rect,
        "curve_time_s": grid.tolist(),
        "curves": curves,
        "shapes": shapes,
        "profiles": profiles,
        "versus": versus,
        "sensitivity": sensitivity,
        "min_distance_m": min(m["min_distance_m"] for m in every),
        "safety_distance_m": every[0]["safety_distance_m"],
        "runs": len(results),
        "loss": loss,
    }


def render_ch5(s: dict) -> dict[str, str]:
    """Markdown blocks from the summary alone."""
    from mascot.systems.online_planner.tuning import THESIS_OPTIMUM

    seeds = s["seeds"]
    sizes = [
        f"Rectangle 100 x 60 m, uniform random bandwidth, mean ± std over {seeds} bandwidth "
        "seeds per N (Figs. 5.4.1-5.4.4; `coverage_vs_time.png` is Fig. 5.4.4):",
        "",
        "| N | coverage (%) | complete | mission time (s) | holes (count, m²) | turns | time in "
        "recovery (s) | path length, all (m) | smallest distance (m) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for n, r in s["sizes"].items():
        sizes.append(
            f"| {n} | {stat(r['coverage_pct'], 1)} | {sum(r['mission_complete'])}/{seeds} | "
            f"{stat(r['mission_time_s'], 0)} | {stat(r['holes'], 1)}, {stat(r['holes_m2'], 0)} "
            f"| {stat(r['turns'], 1)} | {stat(r['time_in_recovery_s'], 0)} | "
            f"{stat(r['path_length_m'], 0)} | {min(r['min_distance_m']):.2f} |"
        )
    times = [float(np.mean(r["mission_time_s"])) for r in s["sizes"].values()]
    shorter = all(b <= a for a, b in zip(times, times[1:], strict=False))
    arrow = " -> ".join(f"{t:.0f}" for t in times)
    sizes += [
        "",
        f"- More agents, shorter missions: mean mission time {arrow} s over N = "
        f"{', '.join(s['sizes'])} ({'monotone' if shorter else 'not monotone'}).",
    ]
    shapes = [
        f"Convex areas, uniform random bandwidth, {seeds} seeds each (Figs. 5.6.1, 5.6.2):",
        "",
        "| area | coverage (%) | lowest | complete | mission time (s) | holes (count, m²) | "
        "time in recovery (s) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, r in s["shapes"].items():
        shapes.append(
            f"| {name} | {stat(r['coverage_pct'], 1)} | {min(r['coverage_pct']):.1f} | "
            f"{sum(r['mission_complete'])}/{seeds} | {stat(r['mission_time_s'], 0)} | "
            f"{stat(r['holes'], 1)}, {stat(r['holes_m2'], 0)} | "
            f"{stat(r['time_in_recovery_s'], 0)} |"
        )
    every = [c for r in (*s["sizes"].values(), *s["shapes"].values()) for c in r["coverage_pct"]]
    toward = stat([100 * t for t in s["shapes"]["pentagon"]["toward_reference"]], 1)
    shapes += [
        "",
        f"- Coverage >= {MIN_COVERAGE_PCT:g} %: {sum(c >= MIN_COVERAGE_PCT for c in every)} of "
        f"{len(every)} rectangle, triangle and pentagon runs (lowest {min(every):.1f} %).",
        f"- Altitude (Fig. 5.6.3, pentagon): where an agent was more than 0.5 m off z_ref, its "
        f"u_z moved it toward z_ref in {toward} % of the samples (|u_z| <= 0.1 m/s).",
        f"- Smallest distance between two agents over all {s['runs']} runs: "
        f"{s['min_distance_m']:.2f} m (2 R_safe = {s['safety_distance_m']:g} m).",
    ]
    profiles = [
        "The union shape's height (mean swath, m) where the bandwidth is high and where it is "
        "low (Sec. 5.6.3, Figs. 5.6.4, 5.6.5; N = 6, 100 m square, the weights of Sec. 5.6.3):",
        "",
        "| profile | swath, high bandwidth (m) | swath, low bandwidth (m) | upper half (m) | "
        "lower half (m) | turns | coverage (%) | mission time (s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, r in s["profiles"].items():
        w = r["swath_width_m"]
        profiles.append(
            f"| {name} | {w['high_bandwidth']:.1f} | {w['low_bandwidth']:.1f} | "
            f"{w['upper_half']:.1f} | {w['lower_half']:.1f} | {r['turns']} | "
            f"{r['coverage_pct']:.1f} | {r['mission_time_s']:.0f} |"
        )
    versus = [
        "The online planner against the boustrophedon baseline (`planner.kind = "
        '"boustrophedon"`: the same swarm, agents, NMPC and start on lanes clipped to the area, '
        "spaced from the union shape; `planner.baseline_altitude` per lane the lowest the "
        "bandwidth supports, `lane`, or fixed at the mean bandwidth's, `mean`, or at z_min), same "
        "scenario, seed 0. Above: the share of agent-samples more than 0.5 m above the altitude "
        "the local bandwidth supports; GSD: the mean ground sample distance, Eq. (3.1), of a "
        "1920-pixel frame:",
        "",
        "| scenario | planner | coverage (%) | mission time (s) | path length, all (m) | "
        "above (%) | GSD (cm/px) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    wins: dict[str, dict[str, int]] = {}
    for label, v in s["versus"].items():
        for name, r in v.items():
            versus.append(
                f"| {label} | {name.replace('_', ' ', 1)} | {r['coverage_pct']:.1f} | "
                f"{r['mission_time_s']:.0f} | {r['path_length_m']:.0f} | "
                f"{100 * r['above_supported']:.1f} | {r['gsd_cm']:.2f} |"
            )
        for key in ("mission_time_s", "above_supported", "gsd_cm"):
            best = min(v, key=lambda name, key=key: v[name][key])
            wins.setdefault(key, {}).setdefault(best, 0)
            wins[key][best] += 1
    what = {"mission_time_s": "shortest mission", "above_supported": "least time above the "
            "supported altitude", "gsd_cm": "finest mean GSD"}  # fmt: skip
    versus += [""] + [
        f"- {what[key]}: "
        + ", ".join(f"{name.replace('_', ' ', 1)} in {k} of {len(s['versus'])}"
                    for name, k in sorted(w.items(), key=lambda item: -item[1]))
        for key, w in wins.items()
    ]  # fmt: skip
    optimum = ", ".join(f"{w} = {v:g}" for w, v in THESIS_OPTIMUM.items())
    sens = [
        f"N = 3 on the rectangle, one weight varied with the others at the thesis' Optuna "
        f"optimum ({optimum}; Sec. 5.7.1), missions capped at {CAP_S:g} s (Figs. 5.7.1-5.7.4; "
        "`sensitivity_<w>.png`; the optimum's own value in bold):",
        "",
        "| weight | value | coverage (%) | mission time (s) | control effort (m²/s²) | path "
        "length (m) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for w, d in s["sensitivity"].items():
        for r in d["rows"]:
            cap = "" if r["mission_complete"] else " (cap)"
            value = f"**{r['value']:g}**" if r["value"] == THESIS_OPTIMUM[w] else f"{r['value']:g}"
            sens.append(
                f"| {w} | {value} | {r['coverage_pct']:.1f} | "
                f"{r['mission_time_s']:.0f}{cap} | {r['control_effort']:.0f} | "
                f"{r['path_length_m']:.0f} |"
            )
    sens += ["", "What the thesis says each figure shows (Sec. 5.7.2-5.7.5):", ""]
    sens += [f"- {w}: {THESIS_SAYS[w]}." for w in s["sensitivity"]]
    summary = [
        f"`mascot reproduce ch5` ({s['runs']} runs, {seeds} seeds per point): coverage "
        f"{min(every):.1f}-{max(every):.1f} % on the rectangle (N = {', '.join(s['sizes'])}), "
        "triangle and "
        f"pentagon; mean mission time {arrow} s for N = "
        f"{', '.join(s['sizes'])}; no pair closer than {s['min_distance_m']:.2f} m "
        f"(2 R_safe = {s['safety_distance_m']:g} m).",
    ]
    lost = loss_table(
        s["loss"],
        {"coverage_pct": ("coverage (%)", 1), "mission_time_s": ("mission time (s)", 0)},
        "Beyond the thesis: the rectangle N = 6 on a lossy channel (`comm.loss`), 5 bandwidth "
        "seeds per loss; the leader's planner counts the footprints the followers last reported, "
        "and the safety filter's guarantee holds only in the runs where it never estimated a "
        "state (last column).",
    )
    return {
        "loss": lost,
        "summary": "\n".join(summary),
        "sizes": "\n".join(sizes),
        "shapes": "\n".join(shapes),
        "profiles": "\n".join(profiles),
        "versus": "\n".join(versus),
        "sensitivity": "\n".join(sens),
    }


CH5 = Reproduction(
    title="Thesis ch. 5 reproduced (`mascot reproduce ch5`)",
    runs=ch5_runs,
    summarise=ch5_summary,
    render=render_ch5,
    figures=("coverage_vs_time.png", *(f"sensitivity_{w}.png" for w in SENSITIVITY)),
    docs_figures={
        "coverage_vs_time.png": "ch5_coverage_vs_time.png",
        **{f"sensitivity_{w}.png": f"ch5_sensitivity_{w}.png" for w in SENSITIVITY},
        "rect_n3_seed0/coverage_map.png": "ch5_rect_n3_coverage.png",
        "rect_n10_seed0/coverage_map.png": "ch5_rect_n10_coverage.png",
        "triangle_seed0/coverage_map.png": "ch5_triangle_n6_coverage.png",
        "pentagon_seed0/coverage_map.png": "ch5_pentagon_n8_coverage.png",
        "pentagon_seed0/altitude.png": "ch5_pentagon_n8_altitude.png",
        "diagonal/coverage_map.png": "ch5_diagonal_n6_coverage.png",
        "horizontal/coverage_map.png": "ch5_horizontal_n6_coverage.png",
        "baseline_lane_rect_n6/coverage_map.png": "ch5_baseline_rect_n6_coverage.png",
        "baseline_lane_horizontal/coverage_map.png": "ch5_baseline_horizontal_coverage.png",
        "baseline_lane_horizontal/altitude.png": "ch5_baseline_horizontal_altitude.png",
    },
)
