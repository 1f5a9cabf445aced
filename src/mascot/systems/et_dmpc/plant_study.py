"""`mascot reproduce quadrotor`: the swarms on the quadrotor plant beside the controllers' own
model (issue 20; thesis Sec. 6.2, 6.6.1-6.6.2).

- the low-level loop's velocity step response against the lag (6.3) the NMPC predicts with;
- experiments A-C (N = 5) at eps = 0, 0.05, 0.2 on both plants, K seeds each (10; 2 with
  --quick), beside Table 6.4 (whose numbers came from the thesis' physics simulator);
- one mission of ch. 4, 5 and 7 on both plants (seed 0), against their own claims.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from mascot.models.dynamics import VelocityLag
from mascot.plots.files import TAB10, save_figures
from mascot.runtime.quadrotor import QuadrotorPlant
from mascot.specs.study import Reproduction, Run, seed_runs, stat
from mascot.systems.et_dmpc.study import EXPERIMENTS, THESIS

__all__ = ["QUADROTOR", "quadrotor_runs", "quadrotor_summary", "render_quadrotor"]

PLANTS = ("model", "quadrotor")
EPSILONS = (0.0, 0.05, 0.20)
# One mission of every other swarm: (label, scenario, the metrics its claims read).
OTHERS = (
    ("ch4_sine_n5", "ch. 4 sine, N = 5"),
    ("ch5_rect_n6", "ch. 5 rectangle, N = 6"),
    ("ch7_grid_n9", "ch. 7 grid, N = 9"),
)
STEPS_MPS = {"horizontal 1 m/s": (1.0, 0.0, 0.0), "vertical 1 m/s": (0.0, 0.0, 1.0)}
TAU_S = 0.3  # Table 6.2


def _plant(kind: str) -> str:
    return f'plant.kind="{kind}"'


def quadrotor_runs(*, quick: bool = False) -> list[Run]:
    k = 2 if quick else 10
    runs = [
        Run(f"{x}_{kind}_eps{e:.2f}_seed{s}", EXPERIMENTS[x],
            (_plant(kind), f"comm.epsilon={e}", f"seed={s}"))
        for x in EXPERIMENTS for e in EPSILONS for kind in PLANTS for s in range(k)
    ]  # fmt: skip
    runs += [Run(f"{name}_{kind}", name, (_plant(kind),)) for name, _ in OTHERS for kind in PLANTS]
    return runs


def step_response(step: tuple[float, float, float], duration_s: float = 3.0) -> dict:
    """The quadrotor's velocity along a step command from hover at 120 Hz, and the lag
    model's (6.3), both sampled at 120 Hz: times s, speeds m/s, and the 63 % and 5 % times."""
    dt = 1.0 / 120.0
    s = np.array(step, dtype=float)
    mag = float(np.linalg.norm(s))
    model = VelocityLag(ts=dt, tau=TAU_S)
    x0 = np.array([[0.0, 0.0, 5.0, 0.0, 0.0, 0.0]])
    plant, lag = QuadrotorPlant(model, x0, ts=dt), x0.copy()
    t = (np.arange(round(duration_s / dt)) + 1) * dt
    quad, pred, tilt = [], [], []
    for _ in t:
        plant.actuate(s[None])
        lag = model.step(lag, s[None])
        quad.append(float(plant.velocities[0] @ s) / mag)
        pred.append(float(lag[0, 3:] @ s) / mag)
        q = plant.body_state[0, 6:10]
        tilt.append(math.degrees(math.acos(min(1.0, 1 - 2 * (q[1] ** 2 + q[2] ** 2)))))

    def times(v: np.ndarray) -> tuple[float, float]:
        outside = np.flatnonzero(np.abs(v - mag) > 0.05 * mag)
        settle = float(t[outside[-1] + 1]) if len(outside) else 0.0
        return float(t[np.argmax(v >= 0.632 * mag)]), settle

    (t63, settle), (lag_t63, lag_settle) = times(np.array(quad)), times(np.array(pred))
    return {
        "t_s": t.tolist(),
        "quadrotor_mps": quad,
        "lag_mps": pred,
        "step_mps": mag,
        "t63_s": t63,
        "settle_5pct_s": settle,
        "lag_t63_s": lag_t63,
        "lag_settle_5pct_s": lag_settle,
        "overshoot_pct": 100.0 * (max(quad) / mag - 1.0),
        "tilt_max_deg": max(tilt),
    }


def _step_figure(steps: dict) -> Figure:
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for i, (name, r) in enumerate(steps.items()):
        ax.plot(r["t_s"], r["quadrotor_mps"], color=TAB10[i], label=f"quadrotor, {name}")
    r = next(iter(steps.values()))  # the lag answers every step alike
    ax.plot(r["t_s"], r["lag_mps"], color="k", linestyle="--", linewidth=1,
            label=f"the NMPC's lag (6.3), tau = {TAU_S} s")  # fmt: skip
    ax.axhline(1.0, color="0.5", linewidth=0.6)
    ax.set_xlabel("time after the step (s)")
    ax.set_ylabel("velocity along the step (m/s)")
    ax.set_title("low-level loop at 120 Hz (Sec. 6.6.2) vs the NMPC's prediction model")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def quadrotor_summary(results: dict[str, dict], out_dir: Path) -> dict:
    steps = {name: step_response(s) for name, s in STEPS_MPS.items()}
    save_figures({"step_response.png": lambda: _step_figure(steps)}, out_dir)
    points: dict = {}
    for x in EXPERIMENTS:
        for e in EPSILONS:
            for kind in PLANTS:
                runs = seed_runs(results, f"{x}_{kind}_eps{e:.2f}")
                if runs:
                    points.setdefault(x, {}).setdefault(f"{e:.2f}", {})[kind] = {
                        "rho": [m["comm_rate_rho"] for m in runs],
                        "rmse_m": [m["formation_rmse_m"] for m in runs],
                        "d_min_m": [m["min_distance_m"] for m in runs],
                        "real_time_factor": [m["real_time_factor"] for m in runs],
                    }
    keys = ("coverage_pct", "mission_complete", "mission_time_s", "min_distance_m",
            "coverage_gap_time_s")  # fmt: skip
    others = {
        name: {kind: {k: results[f"{name}_{kind}"].get(k) for k in keys}
               for kind in PLANTS if f"{name}_{kind}" in results}
        for name, _ in OTHERS
    }  # fmt: skip
    for s in steps.values():  # the curves are in the figure; the summary keeps the numbers
        for k in ("t_s", "quadrotor_mps", "lag_mps"):
            del s[k]
    return {"steps": steps, "points": points, "others": others, "d_safe_m": 2.0}


def render_quadrotor(s: dict) -> dict[str, str]:
    step = [
        "The low-level loop's velocity step response from hover (`step_response.png`; the "
        "NMPC's lag model (6.3) with tau = 0.3 s reaches 63 % at 0.30 s and stays within 5 % "
        "from 0.9 s):",
        "",
        "| step | 63 % at (s) | within 5 % from (s) | overshoot (%) | largest tilt (deg) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name, r in s["steps"].items():
        step.append(f"| {name} | {r['t63_s']:.2f} | {r['settle_5pct_s']:.2f} | "
                    f"{r['overshoot_pct']:.1f} | {r['tilt_max_deg']:.1f} |")  # fmt: skip
    k = len(next(iter(next(iter(s["points"].values())).values()))["model"]["rho"])
    side = [
        f"Experiments A-C, N = 5, {k} seeds per point (mean ± std; d_min the closest approach "
        "over the seeds), on the controllers' own model and on the quadrotor plant; the "
        "thesis' Table 6.4 (eps = 0.05, from its physics simulator) in brackets:",
        "",
        "| exp. | eps | rho, model | rho, quadrotor | RMSE model (m) | RMSE quadrotor (m) "
        "| d_min model (m) | d_min quadrotor (m) | wall / simulated time, model / quadrotor |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    lowest = math.inf
    for x, by_eps in s["points"].items():
        t = THESIS["table_6_4"][x]
        for e, p in by_eps.items():
            m, q = p["model"], p["quadrotor"]
            lowest = min(lowest, min(q["d_min_m"]))
            br = (lambda v: f" [{v}]") if e == "0.05" else (lambda v: "")
            side.append(
                f"| {x} | {e} | {stat(m['rho'])} | {stat(q['rho'])}{br(t['rho'])} | "
                f"{stat(m['rmse_m'])} | {stat(q['rmse_m'])}{br(t['rmse_m'])} | "
                f"{min(m['d_min_m']):.2f} | {min(q['d_min_m']):.2f}{br(t['d_min_m'])} | "
                f"{np.mean(m['real_time_factor']):.3f} / {np.mean(q['real_time_factor']):.3f} |"
            )
    side += ["", f"- Closest approach on the quadrotor plant over every run: {lowest:.3f} m "
             f"(d_safe = {s['d_safe_m']:g} m)."]  # fmt: skip
    other = [
        "The other swarms, one mission each (seed 0), on both plants:",
        "",
        "| mission | plant | coverage (%) | complete | mission time (s) | coverage gap (s) "
        "| smallest distance (m) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    names = dict(OTHERS)
    for name, by_kind in s["others"].items():
        for kind, m in by_kind.items():
            cov = "-" if m["coverage_pct"] is None else f"{m['coverage_pct']:.1f}"
            gap = "-" if m["coverage_gap_time_s"] is None else f"{m['coverage_gap_time_s']:.1f}"
            other.append(
                f"| {names[name]} | {kind} | {cov} | {m['mission_complete']} | "
                f"{m['mission_time_s']:.1f} | {gap} | {m['min_distance_m']:.2f} |"
            )
    return {"step": "\n".join(step), "side_by_side": "\n".join(side), "others": "\n".join(other)}


QUADROTOR = Reproduction(
    title="The swarms on the quadrotor plant (`mascot reproduce quadrotor`)",
    runs=quadrotor_runs,
    summarise=quadrotor_summary,
    render=render_quadrotor,
    figures=("step_response.png",),
    docs_figures={"step_response.png": "quadrotor_step_response.png"},
)
