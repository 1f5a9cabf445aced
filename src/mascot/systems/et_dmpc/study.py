"""`mascot reproduce ch6`: the Monte Carlo study of Sec. 6.6 (Figs. 6.6.3-6.6.9, Tables 6.3,
6.4) beside the thesis' numbers, and beyond it: message loss and delay, and swarms of up to 64
drones with neighbour pruning.

Every point is K runs whose initial positions are drawn within +-1 m of the nominal formation
from seeds 0..K-1 (K = 50 as in the thesis; 2 with --quick, which also keeps N = 5 except for
the scalability points)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mascot.specs.study import Reproduction, Run, stat

__all__ = ["CH6", "THESIS", "ch6_runs", "ch6_summary", "render_ch6"]

EXPERIMENTS = {"A": "ch6_expA_n5", "B": "ch6_expB_n5", "C": "ch6_expC_n5"}
EPSILONS = (0.0, 0.01, 0.02, 0.05, 0.10, 0.15, 0.20, 0.30)
SIZES = (3, 5, 8)
PERIODS = (5, 10, 20)  # Fig. 6.6.6, experiment A, every seed
PARETO_PERIODS = tuple(range(2, 21))  # the Pareto plot's periodic front, A and B
PARETO = ("A", "B")  # the experiments of the Pareto plot (issue 18's goal)
LOSSES = (0.0, 0.1, 0.2)
LOSS_EPSILONS = (0.0, 0.05, 0.2)
SCALE_SIZES = (8, 16, 32, 64)
SCALE_RADIUS_M = 6.0  # two formation slots either side at 2.5 m spacing
# Experiment A's cost over a field with no hotspot, at the middle of (4.19)'s range.
UNIFORM_FIELD = ("bandwidth.hotspots=[]", "bandwidth.base=0.575")
OPERATING_EPS = 0.05  # the thesis' recommended point (Table 6.4)
COMPARABLE_EPS = 0.30  # where the event trigger's rho is that of broadcasting every 5 steps

# Sec. 6.6.5-6.6.12 and Tables 6.3, 6.4 (N = 5 unless stated).
THESIS = {
    "table_6_4": {
        "A": {"rho": 0.30, "rmse_m": 0.14, "rmse_vs_baseline_pct": 4.1, "d_min_m": 2.42},
        "B": {"rho": 0.22, "rmse_m": 0.13, "rmse_vs_baseline_pct": 2.8, "d_min_m": 2.48},
        "C": {"rho": 0.45, "rmse_m": 0.30, "rmse_vs_baseline_pct": 3.5, "d_min_m": 2.31},
    },
    "rho_eps_0.20": {"A": 0.15, "B": 0.12, "C": 0.45},
    "baseline_rmse_m": {"A": "0.13 ± 0.02", "B": "0.12 ± 0.02", "C": "0.28 ± 0.05"},
    "periodic_k5_rmse_m": "0.24 ± 0.04",
    "et_eps_0.05_rmse_m": "0.14 ± 0.02",
    "solve_ms": {3: "1.2 ± 0.8", 5: "1.7 ± 1.2", 8: "2.1 ± 1.4"},
    "rho_across_n": "0.30 ± 0.03",
}


def _label(x: str, n: int, eps: float, seed: int) -> str:
    return f"{x}_n{n}_eps{eps:.2f}_seed{seed}"


def _plan(quick: bool) -> dict:
    """Which (experiment, N, eps) points the study runs, and with how many seeds."""
    k = 2 if quick else 50
    main = [(x, 5 if quick else n, e) for x in EXPERIMENTS for n in SIZES for e in EPSILONS]
    if quick:  # N = 5 everywhere, plus the scalability and Fig. 6.6.7 points
        main = list(dict.fromkeys(main))
        main += [("A", n, e) for n in (3, 8) for e in (0.0, OPERATING_EPS)]
        main += [("C", 8, 0.10)]
    return {
        "seeds": k,
        "main": main,
        "few": min(k, 10),  # seeds of the Pareto, loss and absolute-deviation points
        "scale": SCALE_SIZES[:2] if quick else SCALE_SIZES,
        "pareto_periods": (2, 5, 20) if quick else PARETO_PERIODS,
        "hold_epsilons": (0.0, OPERATING_EPS) if quick else EPSILONS,
    }


def ch6_runs(*, quick: bool = False) -> list[Run]:
    p = _plan(quick)
    runs = [
        Run(_label(x, n, e, s), EXPERIMENTS[x],
            (f"swarm.n_agents={n}", f"comm.epsilon={e}", f"seed={s}"))
        for x, n, e in p["main"] for s in range(p["seeds"])
    ]  # fmt: skip
    runs += [
        Run(f"{x}_periodic{k}_seed{s}", EXPERIMENTS[x],
            ('comm.protocol="periodic"', f"comm.period={k}", f"seed={s}"))
        for x in PARETO for k in sorted({*PERIODS, *p["pareto_periods"]})
        for s in range(p["seeds"] if x == "A" and k in PERIODS else p["few"])
    ]  # fmt: skip
    runs += [  # the thesis' padding of (6.14), beside the default dead reckoning
        Run(f"{x}_hold_eps{e:.2f}_seed{s}", EXPERIMENTS[x],
            ('comm.padding="hold"', f"comm.epsilon={e}", f"seed={s}"))
        for x in PARETO for e in p["hold_epsilons"] for s in range(p["few"])
    ]  # fmt: skip
    runs += [  # what limits A's rate: the altitudes H(b) that follow the measured field
        Run(f"A_uniform_eps{e:.2f}_seed{s}", "ch6_expA_n5",
            (*UNIFORM_FIELD, f"comm.epsilon={e}", f"seed={s}"))
        for e in (0.0, OPERATING_EPS) for s in range(p["few"])
    ]  # fmt: skip
    runs += [
        Run(f"A_absolute_eps{e:.2f}_seed{s}", "ch6_expA_n5",
            ('comm.deviation="absolute"', f"comm.epsilon={e}", f"seed={s}"))
        for e in (OPERATING_EPS, 0.20) for s in range(p["few"])
    ]  # fmt: skip
    runs += [
        Run(f"A_loss{q:.1f}_eps{e:.2f}_seed{s}", "ch6_expA_n5",
            (f"comm.loss={q}", "comm.delay_steps=1", f"comm.epsilon={e}", f"seed={s}"))
        for q in LOSSES for e in LOSS_EPSILONS for s in range(p["few"])
    ]  # fmt: skip
    runs += [
        Run(f"A_scale_n{n}", "ch6_expA_n5",
            (f"swarm.n_agents={n}", f"comm.radius_m={SCALE_RADIUS_M}", "seed=0"))
        for n in p["scale"]
    ]  # fmt: skip
    runs.append(Run("heatmap", "ch6_expA_n5", ("seed=0",), keep_folder=True))
    # Every N = 5 run first: an interrupted study has its operating points.
    return sorted(runs, key=lambda r: "swarm.n_agents=5" not in r.overrides and
                  r.overrides[0].startswith("swarm."))  # fmt: skip


def _shipped(name: str):
    """A shipped scenario as the study runs it (no run overrides its start margin)."""
    from mascot.scenarios.files import EXPERIMENTS_DIR
    from mascot.scenarios.loading import load_as
    from mascot.systems.et_dmpc.schema import EtDmpcScenario

    return load_as(EtDmpcScenario, EXPERIMENTS_DIR / f"{name}.toml")


def _seeds(results: dict[str, dict], prefix: str) -> list[dict]:
    return [m for label, m in results.items() if label.rsplit("_seed", 1)[0] == prefix]


def _point(runs: list[dict]) -> dict:
    """The lists a point's tables and plots read."""
    keys = {
        "rho": "comm_rate_rho",
        "rmse_m": "formation_rmse_m",
        "rmse_in_flight_m": "formation_rmse_in_flight_m",
        "d_min_m": "min_distance_m",
        "d_min_in_flight_m": "min_distance_in_flight_m",
        "solve_ms_median": "solve_ms_median",
        "solve_ms_p95": "solve_ms_p95",
        "trigger_ms_median": "trigger_ms_median",
        "solver_failures": "solver_failures",
        "bytes_total": "bytes_sent",
    }
    out = {k: [m[v]["total"] if v == "bytes_sent" else m[v] for m in runs] for k, v in keys.items()}
    out["runs"] = len(runs)
    return out


def ch6_summary(results: dict[str, dict], out_dir: Path) -> dict:
    from mascot.systems.et_dmpc.study_plots import save_study_figures

    points: dict[str, dict[str, dict[str, dict]]] = {}
    for label in results:
        head = label.rsplit("_seed", 1)[0]
        parts = head.split("_")
        if len(parts) == 3 and parts[1].startswith("n") and parts[2].startswith("eps"):
            x, n, e = parts[0], parts[1][1:], parts[2][3:]
            points.setdefault(x, {}).setdefault(n, {})[e] = None
    for x, by_n in points.items():
        for n, by_eps in by_n.items():
            for e in sorted(by_eps, key=float):
                by_eps[e] = _point(_seeds(results, f"{x}_n{n}_eps{e}"))
    periodic = {
        x: {str(k): p for k in sorted({*PERIODS, *PARETO_PERIODS})
            if (p := _point(_seeds(results, f"{x}_periodic{k}")))["runs"]}
        for x in PARETO
    }  # fmt: skip
    hold = {
        x: {f"{e:.2f}": p for e in EPSILONS
            if (p := _point(_seeds(results, f"{x}_hold_eps{e:.2f}")))["runs"]}
        for x in PARETO
    }  # fmt: skip
    uniform = {f"{e:.2f}": _point(_seeds(results, f"A_uniform_eps{e:.2f}"))
               for e in (0.0, OPERATING_EPS)}  # fmt: skip
    absolute = {f"{e:.2f}": _point(_seeds(results, f"A_absolute_eps{e:.2f}"))
                for e in (OPERATING_EPS, 0.20)}  # fmt: skip
    loss = {
        f"{q:.1f}": {f"{e:.2f}": _point(_seeds(results, f"A_loss{q:.1f}_eps{e:.2f}"))
                     for e in LOSS_EPSILONS}
        for q in LOSSES
    }  # fmt: skip
    scale = {
        label.split("_n")[1]: {
            "solve_ms_median": m["solve_ms_median"],
            "solve_ms_p95": m["solve_ms_p95"],
            "real_time_factor": m["real_time_factor"],
            "rho": m["comm_rate_rho"],
            "rmse_m": m["formation_rmse_m"],
            "d_min_m": m["min_distance_m"],
        }
        for label, m in results.items()
        if label.startswith("A_scale_n")
    }
    series = {
        label: results[label]["min_distance_per_second_m"]
        for label in results
        if label.startswith("C_n8_eps0.10_seed")
    }
    d_safe = results["heatmap"]["safety_distance_m"]
    within = [
        m["min_distance_m"]
        for label, m in results.items()
        if "_eps" in label
        and "absolute" not in label  # the finding's variant, reported apart
        and float(label.split("_eps")[1].split("_")[0]) <= 0.2
    ]
    summary = {
        "seeds": max(
            p["runs"]
            for by_n in points.values()
            for by_eps in by_n.values()
            for p in by_eps.values()
        ),  # fmt: skip
        "points": points,
        "periodic": periodic,
        "fig_6_6_6_periods": list(PERIODS),
        "hold": hold,
        "uniform_field": uniform,
        "in_flight_from_s": results["heatmap"]["in_flight_from_s"],
        "start_margin_m": _shipped(EXPERIMENTS["A"]).swarm.start_margin_m,
        "absolute": absolute,
        "loss": loss,
        "scale": scale,
        "d_safe_m": d_safe,
        "d_min_all_runs_eps_le_0.2_m": min(within),
        "runs": len(results),
    }
    save_study_figures(summary, series, out_dir)
    return summary


def _mean(values: list[float]) -> float:
    return float(np.mean(values))


def _vs_baseline(by_eps: dict, e: str, key: str = "rmse_m") -> float:
    """The RMSE (`key`) of point e against the time-triggered one (eps = 0), %."""
    return 100.0 * (_mean(by_eps[e][key]) / _mean(by_eps["0.00"][key]) - 1.0)


def _closest_rho(by_k: dict, rho: float) -> str:
    """The period whose mean rho is closest to `rho`."""
    return min(by_k, key=lambda k: abs(_mean(by_k[k]["rho"]) - rho))


def render_ch6(s: dict) -> dict[str, str]:
    """Markdown blocks of the ch. 6 study, from its summary alone."""
    pts, th = s["points"], THESIS
    op = f"{OPERATING_EPS:.2f}"
    flight = f"t >= {s['in_flight_from_s']:g} s"
    t64 = [
        f"Table 6.4 at eps = {OPERATING_EPS}, N = 5 ({s['seeds']} runs per point; thesis in "
        f"brackets). In flight: {flight}, after the start from within +-1 m of the slots; "
        "d_min is the closest approach in flight, which the thesis' 2.31-2.48 m most plausibly "
        "is (the whole run's is the closest start, drawn >= d_safe + "
        f"{s['start_margin_m']:g} m):",
        "",
        "| | Exp. A | Exp. B | Exp. C |",
        "| --- | --- | --- | --- |",
    ]
    rows = {
        "comm. rate rho": lambda x, p: f"{stat(p['rho'])} ({th['table_6_4'][x]['rho']:.2f})",
        "comm. reduction": lambda x, p: (
            f"{100 * (1 - _mean(p['rho'])):.0f}% ({100 * (1 - th['table_6_4'][x]['rho']):.0f}%)"
        ),
        "RMSE, whole run (m)": lambda x, p: (
            f"{stat(p['rmse_m'], 3)} ({th['table_6_4'][x]['rmse_m']:.2f})"
        ),
        "RMSE vs baseline": lambda x, p: (
            f"{_vs_baseline(pts[x]['5'], op):+.1f}% "
            f"({th['table_6_4'][x]['rmse_vs_baseline_pct']:+.1f}%)"
        ),
        "RMSE in flight (m)": lambda x, p: stat(p["rmse_in_flight_m"], 3),
        "RMSE in flight vs baseline": lambda x, p: (
            f"{_vs_baseline(pts[x]['5'], op, 'rmse_in_flight_m'):+.1f}%"
        ),
        "d_min in flight (m)": lambda x, p: (
            f"{min(p['d_min_in_flight_m']):.2f} ({th['table_6_4'][x]['d_min_m']:.2f})"
        ),
        "safety margin in flight (m)": lambda x, p: (
            f"{min(p['d_min_in_flight_m']) - s['d_safe_m']:.2f} "
            f"({th['table_6_4'][x]['d_min_m'] - 2.0:.2f})"
        ),
        "d_min, whole run (m)": lambda x, p: f"{min(p['d_min_m']):.2f}",
    }
    for name, cell in rows.items():
        t64.append(f"| {name} | " + " | ".join(cell(x, pts[x]["5"][op]) for x in "ABC") + " |")

    pareto = [
        f"Past the thesis' Pareto point (Fig. 6.6.5): eps = {OPERATING_EPS}, N = 5, against the "
        "time-triggered baseline of the same padding; the periodic broadcast whose rho is "
        "closest. Thesis: A rho 0.30 at +4.1 %, B 0.22 at +2.8 %; ET 0.14 m against periodic "
        "0.24 m at equal rho.",
        "",
        "| exp. | padding (6.14) | runs | rho | RMSE vs TT | in flight vs TT | periodic k, rho | "
        "RMSE ET / periodic (m) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for x in s["hold"]:
        for padding, by_eps in (("extrapolate (default)", pts[x]["5"]), ("hold", s["hold"][x])):
            if op not in by_eps or "0.00" not in by_eps:
                continue
            p = by_eps[op]
            k = _closest_rho(s["periodic"][x], _mean(p["rho"]))
            q = s["periodic"][x][k]
            pareto.append(
                f"| {x} | {padding} | {p['runs']} | {stat(p['rho'])} | "
                f"{_vs_baseline(by_eps, op):+.1f}% | "
                f"{_vs_baseline(by_eps, op, 'rmse_in_flight_m'):+.1f}% | "
                f"{k}, {stat(q['rho'])} | {_mean(p['rmse_m']):.3f} / {_mean(q['rmse_m']):.3f} |"
            )

    u = s["uniform_field"]
    pareto += [
        "",
        f"What limits A: the same runs over a field with no hotspot (b = "
        f"{UNIFORM_FIELD[1].split('=')[1]} everywhere, so H(b) is constant; "
        f"{u[op]['runs']} runs): rho {stat(u[op]['rho'])} at eps = {OPERATING_EPS}, RMSE "
        f"{_vs_baseline(u, op):+.1f}% (in flight {_vs_baseline(u, op, 'rmse_in_flight_m'):+.1f}%) "
        "against its time-triggered runs. The altitude each drone reads off its measured "
        "bandwidth changes every step and no plan predicts it.",
    ]

    sweep = [
        "rho and formation RMSE against eps, N = 5 (Figs. 6.6.3, 6.6.4):",
        "",
        "| eps | rho A | rho B | rho C | RMSE A (m) | RMSE B (m) | RMSE C (m) | d_min (m) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for e in pts["A"]["5"]:
        cells = [stat(pts[x]["5"][e]["rho"]) for x in "ABC"]
        cells += [f"{stat(pts[x]['5'][e]['rmse_m'], 3)} ({_vs_baseline(pts[x]['5'], e):+.1f}%)"
                  for x in "ABC"]  # fmt: skip
        cells.append(f"{min(min(pts[x]['5'][e]['d_min_m']) for x in 'ABC'):.2f}")
        sweep.append(f"| {e} | " + " | ".join(cells) + " |")
    sweep += [
        "",
        f"Thesis: rho A 0.30 at eps 0.05 and {th['rho_eps_0.20']['A']} at 0.20, B "
        f"{th['rho_eps_0.20']['B']}, C {th['rho_eps_0.20']['C']} at 0.20; baseline RMSE A "
        f"{th['baseline_rmse_m']['A']}, B {th['baseline_rmse_m']['B']}, C "
        f"{th['baseline_rmse_m']['C']} m; RMSE within +3 % up to eps 0.10, +5-8 % at 0.20.",
    ]
    a5, periodic = pts["A"]["5"], s["periodic"]["A"]
    per = [
        "Event trigger against periodic broadcasts, experiment A, N = 5 (Fig. 6.6.6):",
        "",
        "| protocol | rho | RMSE (m) | d_min (m) |",
        "| --- | --- | --- | --- |",
        f"| time-triggered | {stat(a5['0.00']['rho'])} | {stat(a5['0.00']['rmse_m'], 3)} | "
        f"{min(a5['0.00']['d_min_m']):.2f} |",
        f"| event, eps = {OPERATING_EPS} | {stat(a5[op]['rho'])} | {stat(a5[op]['rmse_m'], 3)} | "
        f"{min(a5[op]['d_min_m']):.2f} |",
    ]
    comparable = f"{COMPARABLE_EPS:.2f}"
    per.append(
        f"| event, eps = {COMPARABLE_EPS} (rho comparable to k = 5) | "
        f"{stat(a5[comparable]['rho'])} | {stat(a5[comparable]['rmse_m'], 3)} | "
        f"{min(a5[comparable]['d_min_m']):.2f} |"
    )
    for k, p in ((k, periodic[str(k)]) for k in PERIODS if str(k) in periodic):
        per.append(f"| periodic, k = {k} | {stat(p['rho'])} | {stat(p['rmse_m'], 3)} | "
                   f"{min(p['d_min_m']):.2f} |")  # fmt: skip
    per.append(f"\nThesis: periodic k = 5 RMSE {th['periodic_k5_rmse_m']} m at rho ~ 0.20 against "
               f"{th['et_eps_0.05_rmse_m']} m for the event trigger at eps = 0.05.")  # fmt: skip

    sizes = sorted(pts["A"], key=int)
    scal = [
        f"Experiment A across N at eps = {OPERATING_EPS} (Fig. 6.6.9, Table 6.3; solve time per "
        "agent and step, this machine, default backend):",
        "",
        "| N | rho | RMSE (m) | RMSE at eps = 0 (m) | solve median (ms) | solve p95 (ms) | "
        "trigger (ms) | thesis solve (ms) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for n in sizes:
        p = pts["A"][n].get(op)
        if p is None:
            continue
        base = pts["A"][n].get("0.00")
        scal.append(
            f"| {n} | {stat(p['rho'])} | {stat(p['rmse_m'], 3)} | "
            f"{stat(base['rmse_m'], 3) if base else '-'} | {stat(p['solve_ms_median'], 3)} | "
            f"{stat(p['solve_ms_p95'], 3)} | {stat(p['trigger_ms_median'], 3)} | "
            f"{th['solve_ms'].get(int(n), '-')} |"
        )
    loss = [
        "Beyond the thesis: message loss (each copy lost with the given probability) and a "
        "one-step delay, experiment A, N = 5:",
        "",
        "| loss | eps | rho | RMSE (m) | d_min (m) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for q, by_eps in s["loss"].items():
        for e, p in by_eps.items():
            loss.append(f"| {float(q):.0%} | {e} | {stat(p['rho'])} | {stat(p['rmse_m'], 3)} | "
                        f"{min(p['d_min_m']):.2f} |")  # fmt: skip
    scale = [
        f"Beyond the thesis: experiment A with neighbour pruning (comm.radius_m = "
        f"{SCALE_RADIUS_M:g}, at most 8 neighbours planned around), one run each:",
        "",
        "| N | solve median (ms) | solve p95 (ms) | wall / simulated time | rho | RMSE (m) | "
        "d_min (m) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for n, p in sorted(s["scale"].items(), key=lambda kv: int(kv[0])):
        scale.append(
            f"| {n} | {p['solve_ms_median']:.3f} | {p['solve_ms_p95']:.3f} | "
            f"{p['real_time_factor']:.2f} | {p['rho']:.3f} | {p['rmse_m']:.3f} | "
            f"{p['d_min_m']:.2f} |"
        )
    finding = [
        "The deviation (6.15) as printed normalises by the absolute positions, so the same "
        "deviation counts less the farther the swarm is from the frame's origin. On the "
        "shipped mission (area [0, 20] m x [0, 20] m), experiment A, N = 5:",
        "",
        "| deviation | eps | rho | RMSE (m) | d_min (m) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for e, p in s["absolute"].items():
        rel = a5[e]
        finding.append(f"| as printed (absolute) | {e} | {stat(p['rho'])} | "
                       f"{stat(p['rmse_m'], 3)} | {min(p['d_min_m']):.2f} |")  # fmt: skip
        finding.append(f"| relative (default) | {e} | {stat(rel['rho'])} | "
                       f"{stat(rel['rmse_m'], 3)} | {min(rel['d_min_m']):.2f} |")  # fmt: skip
    d_safe = s["d_safe_m"]
    held = {x: {"5 (hold)": by_eps} for x, by_eps in s["hold"].items()}
    below = [
        (x, n, e, d)
        for group in (pts, held)
        for x, by_n in group.items()
        for n, by_eps in by_n.items()
        for e, p in by_eps.items()
        for d in p["d_min_m"]
        if d < d_safe
    ]
    low = s["d_min_all_runs_eps_le_0.2_m"]
    summary = [
        f"{s['runs']} runs; smallest distance between two drones over every run at eps <= 0.2 "
        f"(loss runs included): {low:.6f} m (d_safe = {d_safe:g} m, margin "
        f"{1e3 * (low - d_safe):+.3f} mm)."
    ]
    if below:
        where = sorted({f"{x}, N = {n}, eps = {e}" for x, n, e, _ in below})
        summary.append(
            f"{len(below)} runs dip below d_safe, by at most "
            f"{1e6 * (d_safe - min(d for *_, d in below)):.1f} um: {'; '.join(where)}."
        )
    return {
        "summary": " ".join(summary),
        "table_6_4": "\n".join(t64),
        "pareto": "\n".join(pareto),
        "sweep": "\n".join(sweep),
        "periodic": "\n".join(per),
        "scalability": "\n".join(scal),
        "loss": "\n".join(loss),
        "scale": "\n".join(scale),
        "deviation": "\n".join(finding),
    }


CH6 = Reproduction(
    title="Thesis ch. 6 reproduced (`mascot reproduce ch6`)",
    runs=ch6_runs,
    summarise=ch6_summary,
    render=render_ch6,
    figures=(
        "rho_vs_eps.png",
        "rmse_vs_eps.png",
        "pareto.png",
        "periodic.png",
        "min_distance_runs.png",
        "scalability.png",
        "heatmap/trigger_heatmap.png",
    ),
    docs_figures={
        "rho_vs_eps.png": "ch6_rho_vs_eps.png",
        "rmse_vs_eps.png": "ch6_rmse_vs_eps.png",
        "pareto.png": "ch6_pareto.png",
        "periodic.png": "ch6_periodic.png",
        "min_distance_runs.png": "ch6_min_distance.png",
        "scalability.png": "ch6_scalability.png",
        "heatmap/trigger_heatmap.png": "ch6_trigger_heatmap.png",
    },
)
