"""The fixed-altitude boustrophedon baseline of the ch. 5 coverage mission: the lawnmower path
the online planner adapts (thesis Sec. 5.3), flown at one altitude, on the same area and
bandwidth field, run and measured by the same mission, result and metrics code
(`swarm.mission.Mission`, `CoverageResult`, `coverage_metrics`).

The plan, decided once before take-off from the scenario (all lengths m, speeds m/s):

- altitude z_b = z-bar(b_mean), Eq. (4.19), with b_mean the mean of the bandwidth field over
  the area's raster cells (`planner.cell_m`); footprint half side R_b = z_b tan(phi/2), (4.8);
- formation: the N agents line abreast across the lanes (along y), centred on the lane, a
  spacing s = 2 R_b (1 - L_thr/100) apart (adjacent footprints overlap by `planner.l_thr_pct`
  percent of a side), never less than 2 R_safe (5.4) (by 1e-9 relative: the round-off of
  the positions cannot bring a pair below it); the leader (agent 0) in the middle slot
  (the upper middle one for even N), the followers in the other slots from the top down;
- path: the formation's boustrophedon (`planners.boustrophedon`) for its footprint, the
  rectangle of half extents R_b along the lanes and (N - 1) s / 2 + R_b across them; lanes
  spaced by the formation's swath less the same overlap, (N - 1) s + 2 R_b (1 - L_thr/100);
- each agent flies its own copy of that path shifted by its slot's offset in y, its arc-length
  reference advancing at the leader's speed `nmpc.leader_uxy_max_mps` once the swarm has
  climbed (or descended) from `swarm.initial_altitude_m` to z_b at `nmpc.uz_max_mps`.

The agents are independent (`BaselineAgent`, no messages): on paths that are translates of
each other, with equal references and identical dynamics, they keep their slot offsets at
every sample, turns included, so no pair comes closer than s >= 2 R_safe. The mission ends
when every agent has reached its path's end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mascot.errors import ConfigError
from mascot.metrics.coverage_grid import CoverageGrid
from mascot.models.dynamics import SingleIntegrator
from mascot.planners.boustrophedon import boustrophedon_lanes
from mascot.planners.paths import ArcLengthPath
from mascot.runtime.agent import Schedule, StepContext, StepOutput
from mascot.runtime.executor import ExecutorTrace
from mascot.swarm.leader_follower.result import leader_follower_result
from mascot.swarm.mission import Mission
from mascot.swarm.sensing import BandwidthSensors, Measurement
from mascot.swarm.world import altitude_map, build_field, build_plant, build_transport
from mascot.systems.online_planner.result import CoverageResult, planner_fields
from mascot.systems.online_planner.schema import OnlineCoverageScenario

__all__ = [
    "BaselineAgent",
    "BaselinePlan",
    "baseline_plan",
    "build_baseline_mission",
    "mean_bandwidth",
]

# An agent is at its path's end (`done`) within this distance of it, m.
DONE_TOLERANCE_M = 0.01
_ALONE: Schedule = (frozenset(),)  # one round, no message
# A spacing floored at 2 R_safe is this much (relative) larger, so that the round-off of the
# positions (~1e-14 m) never brings a pair below 2 R_safe.
_SAFE_MARGIN = 1e-9


@dataclass(frozen=True)
class BaselinePlan:
    """The baseline's plan (module docstring); lengths m.

    Attributes
    ----------
    z_m : z_b, the flight altitude, Eq. (4.19) of the mean bandwidth
    b_mean_kbps : the mean bandwidth over the area that gives it
    half_side_m : R_b = z_b tan(phi/2), each footprint's half side
    spacing_m : s, the distance between adjacent agents across the lane
    offsets_m : (N,) each agent's y offset from the formation's centre (agent 0 the leader)
    swath_m : the distance between lanes
    lanes : (L, 2, 2) the formation centre's lanes, start and end in flight order
    centre_path : (M, 2) the formation centre's path (lanes and connecting segments)
    """

    z_m: float
    b_mean_kbps: float
    half_side_m: float
    spacing_m: float
    offsets_m: np.ndarray
    swath_m: float
    lanes: np.ndarray
    centre_path: np.ndarray


def _lane_arcs(lanes: np.ndarray) -> np.ndarray:
    """(L, 2) m, the arc-length interval of each lane along the snake through `lanes`."""
    points = lanes.reshape(-1, 2)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    return s.reshape(-1, 2)


def baseline_plan(sc: OnlineCoverageScenario, b_mean_kbps: float | None = None) -> BaselinePlan:
    """The baseline's plan (module docstring) for the mean bandwidth `b_mean_kbps` over the
    area (None: that of the scenario's field, `mean_bandwidth`). ConfigError, naming the key,
    if adjacent footprints would not overlap at a spacing of 2 R_safe."""
    if b_mean_kbps is None:
        b_mean_kbps = mean_bandwidth(sc, build_field(sc))
    z = altitude_map(sc)(b_mean_kbps)
    half = z * math.tan(math.radians(sc.camera.aperture_deg) / 2)
    keep = 1.0 - sc.planner.l_thr_pct / 100.0  # fraction of a side not overlapped
    spacing = max(2 * half * keep, 2 * sc.nmpc.r_safe_m * (1 + _SAFE_MARGIN))
    if spacing >= 2 * half:
        raise ConfigError(
            f"nmpc.r_safe_m: adjacent agents 2 R_safe = {2 * sc.nmpc.r_safe_m:g} m apart leave "
            f"gaps between their {2 * half:.2f} m footprints at the baseline's altitude "
            f"{z:.2f} m; widen camera.aperture_deg or lower nmpc.r_safe_m"
        )
    n = sc.swarm.n_agents
    slots = ((n - 1) / 2 - np.arange(n)) * spacing  # y offsets, top slot first
    lead = (n - 1) // 2
    offsets = np.concatenate([[slots[lead]], np.delete(slots, lead)])
    swath = (n - 1) * spacing + 2 * half * keep
    lanes = boustrophedon_lanes(
        sc.area.polygon, swath_m=swath, inset_m=(n - 1) * spacing / 2 + half, end_inset_m=half
    )
    points = lanes.reshape(-1, 2)
    moves = np.concatenate([[True], np.any(np.diff(points, axis=0) != 0, axis=1)])
    return BaselinePlan(
        z_m=z,
        b_mean_kbps=float(b_mean_kbps),
        half_side_m=half,
        spacing_m=spacing,
        offsets_m=offsets,
        swath_m=swath,
        lanes=lanes,
        centre_path=points[moves],
    )


class BaselineAgent:
    """One agent of the baseline: it flies its own path at the plan's altitude, alone.

    Reference: arc length s_k = v Ts max(0, k - k_0) at sample k (v the leader's speed, k_0
    the samples of the climb to z_b), the point r_k of the path at s_k. Command at sample k
    from the measured position p_k = (x, y, z): u_xy = clip((r_{k+1} - p_xy) / Ts, +-u_xy,max)
    per axis, u_z = clip((z_b - z) / Ts, +-u_z,max): a P law of gain 1/Ts on the one-step-ahead
    reference, deadbeat (exact tracking) wherever the bounds do not bind.

    It sends nothing and reads no message (one round a step); its info: `path_point` (2,) m,
    r_{k+1}, the point it steers to; `turning`, r_{k+1} lies on a connecting segment between
    lanes; `done`, its reference is at the path's end and it is within `DONE_TOLERANCE_M` of it;
    `planner_p` nan (no online planner); and `recovery`, `solve_ms`, `solver_failed`,
    `safety_active`, `stale_states` (False, 0, False, False, 0) for the mission's result, which
    has them for every ch. 5 agent.
    """

    def __init__(
        self,
        index: int,
        path: np.ndarray,
        *,
        lane_arcs: np.ndarray,
        z_m: float,
        speed_mps: float,
        uxy_max_mps: float,
        uz_max_mps: float,
        ts_s: float,
        start_step: int,
    ) -> None:
        self.index = index
        self.path = ArcLengthPath(np.asarray(path, dtype=float))
        self.lane_arcs = np.asarray(lane_arcs, dtype=float)  # (L, 2) m
        self.z = float(z_m)
        self.speed = float(speed_mps)
        self.uxy_max = float(uxy_max_mps)
        self.uz_max = float(uz_max_mps)
        self.ts = float(ts_s)
        self.start_step = int(start_step)
        box = np.array([self.uxy_max, self.uxy_max, self.uz_max])
        self.bounds = (-box, box)

    def reset(self, seed: int) -> None:
        """Nothing to forget: the agent is a function of the time and its measurement."""

    def schedule(self, k: int) -> Schedule:
        return _ALONE

    def _arc(self, k: int) -> float:
        """Arc length of the reference at sample k, m (clipped to the path's length)."""
        return min(self.speed * self.ts * max(0, k - self.start_step), self.path.length)

    def _turning(self, s: float) -> bool:
        """Arc length s lies strictly between the end of a lane and the start of the next."""
        ends, starts = self.lane_arcs[:-1, 1], self.lane_arcs[1:, 0]
        return bool(np.any((s > ends) & (s < starts)))

    def step(self, ctx: StepContext, measurement: Measurement, inbox: list) -> StepOutput:
        """The command of step ctx.k (class docstring)."""
        k = ctx.k
        p = np.asarray(measurement.position, dtype=float)
        s_next = self._arc(k + 1)
        ref = self.path.point(s_next)
        u_xy = np.clip((ref - p[:2]) / self.ts, -self.uxy_max, self.uxy_max)
        u_z = np.clip((self.z - p[2]) / self.ts, -self.uz_max, self.uz_max)
        done = self._arc(k) >= self.path.length and bool(
            np.linalg.norm(p[:2] - self.path.end) <= DONE_TOLERANCE_M
        )
        info = {
            "path_point": ref,
            "planner_p": math.nan,
            "turning": self._turning(s_next),
            "done": done,
            "recovery": False,
            "solve_ms": 0.0,
            "solver_failed": False,
            "safety_active": False,
            "stale_states": 0,
        }
        return StepOutput(np.array([u_xy[0], u_xy[1], u_z]), [], info)


def mean_bandwidth(sc: OnlineCoverageScenario, field) -> float:
    """Mean of the bandwidth field (kbit/s) over the centres of the area's raster cells of
    side `planner.cell_m` (those inside the area, as the coverage metric counts them)."""
    grid = CoverageGrid(sc.area.polygon, cell_m=sc.planner.cell_m)
    xs, ys = grid.cell_centres()
    x, y = np.meshgrid(xs, ys)  # (ny, nx), as `grid.inside`
    return float(np.mean(field(x[grid.inside], y[grid.inside])))


def build_baseline_mission(sc: OnlineCoverageScenario) -> Mission:
    """Wire the fixed-altitude boustrophedon baseline of a ch. 5 scenario (module docstring);
    the agents start at their slots at the path's start at `swarm.initial_altitude_m`."""
    field = build_field(sc)
    plan = baseline_plan(sc, mean_bandwidth(sc, field))
    ts, nm, n = sc.simulation.ts_s, sc.nmpc, sc.swarm.n_agents
    z0 = sc.swarm.initial_altitude_m
    # Samples to reach z_b at the vertical speed bound (to 1e-9 of a sample: no extra sample
    # for a round-off).
    start_step = max(0, math.ceil(abs(plan.z_m - z0) / (nm.uz_max_mps * ts) - 1e-9))
    arcs = _lane_arcs(plan.lanes)
    agents = []
    for i in range(n):
        path = plan.centre_path + np.array([0.0, plan.offsets_m[i]])
        agents.append(
            BaselineAgent(
                i,
                path,
                lane_arcs=arcs,
                z_m=plan.z_m,
                speed_mps=nm.leader_uxy_max_mps,
                uxy_max_mps=nm.leader_uxy_max_mps if i == 0 else nm.follower_uxy_max_mps,
                uz_max_mps=nm.uz_max_mps,
                ts_s=ts,
                start_step=start_step,
            )
        )
    start = plan.centre_path[0]
    pos0 = np.column_stack([np.full(n, start[0]), start[1] + plan.offsets_m, np.full(n, z0)])
    order = np.argsort(-plan.offsets_m)  # agents from the top slot down
    edges = np.column_stack([order[:-1], order[1:]])  # adjacent slots
    model = SingleIntegrator(ts)

    def stop(k: int, states: np.ndarray, info: list[dict]) -> bool:
        return all(bool(i["done"]) for i in info)

    def result(trace: ExecutorTrace) -> CoverageResult:
        fields = planner_fields(trace, pos0[0, :2])
        fields["path_xy"] = plan.centre_path + np.array([0.0, plan.offsets_m[0]])
        return leader_follower_result(
            CoverageResult, trace, field=field, altitude=altitude_map(sc),
            area_vertices=sc.area.vertices_array, actuation_edges=edges,
            aperture_deg=sc.camera.aperture_deg, r_safe_m=nm.r_safe_m, ts_s=ts, **fields,
        )  # fmt: skip

    return Mission(
        plant=build_plant(sc.plant, model, pos0),
        agents=agents,
        sensors=BandwidthSensors(field),
        transport=build_transport(sc.comm),
        stop=stop,
        result=result,
        steps=int(round(sc.simulation.max_time_s / ts)),
        ts=ts,
        seed=sc.seed,
    )
