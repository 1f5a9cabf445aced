"""Closed loop of the grid formation on a predefined path (thesis ch. 7).

Every control period each agent measures the bandwidth below it (-> its reference altitude,
Eq. (4.19)), computes its planar reference from its neighbours' current positions and footprint
sizes (Eqs. (7.3)-(7.26); the leader's is its carrot on the path), and applies the
bounded-velocity law (7.27) to its double integrator (7.1). The plant is integrated exactly for
the zero-order-held acceleration: p += v dt + u dt^2 / 2, v += u dt. All agents are updated at
once with array operations (no per-agent Python loop).

With `rendezvous_start` set, the swarm first flies from there into its grid (planners.rendezvous)
at the initial altitude, and the mission starts once every agent has reached its cell.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mascot.controllers.bounded_velocity import bounded_velocity_control
from mascot.environment.bandwidth import BandwidthField, reference_altitude
from mascot.planners.grid_formation import GridLayout, formation_offsets, grid_references
from mascot.planners.paths import ArcLengthPath
from mascot.planners.rendezvous import rendezvous_reference
from mascot.simulation.grid_results import GridResult

__all__ = ["GridMission", "pursuit_lag"]

ProgressCallback = Callable[[float, float], None]


def pursuit_lag(speed_mps: float, *, kp: float, kd: float, m: float) -> float:
    """Steady distance, m, by which (7.27) trails a reference moving at constant `speed_mps`.

    Setting u = 0 at v = speed in (7.27) gives e = (K_d / K_p) tan^2(pi v / 2M) / v. A follower
    trails its neighbour by this much on top of the gamma it was asked for, so the agents behind
    the leader detach once it exceeds gamma (see docs/thesis-notes.md).
    """
    if speed_mps <= 0:
        return 0.0
    return kd / kp * np.tan(np.pi * speed_mps / (2 * m)) ** 2 / speed_mps


@dataclass
class GridMission:
    """A wired ch. 7 mission: built by `mascot.scenarios.build_grid`, run with `run()`."""

    layout: GridLayout
    path: ArcLengthPath
    path_speed: float  # m/s, speed of the leader's carrot along the path
    field: BandwidthField
    b_range: tuple[float, float]  # kbit/s
    z_range: tuple[float, float]  # m
    z0: float  # m, initial altitude
    kp: float
    kd: float
    m: float
    gamma: float
    corner_rule: str  # "blend" or "thesis", see grid_references
    ts: float
    max_time: float  # s of mission (the rendezvous comes on top)
    aperture_deg: float
    r_safe: float
    area_bounds: tuple[float, float, float, float]
    rendezvous_start: np.ndarray | None = None  # (N, 2) m, agent a starts here for cell a
    rendezvous_speed: float = 0.5  # m/s of the longest line's reference
    rendezvous_tolerance: float = 0.1  # m (and m/s): every agent at its cell, nearly at rest
    rendezvous_settle_s: float = 120.0  # s allowed after the lines' references have arrived
    goal_tolerance: float = 1.0  # m, leader distance to the path's end that completes it

    def grid_at_start(self) -> np.ndarray:
        """(N, 2) m, the admissible grid around the path's start at the initial altitude."""
        d0 = self.z0 * np.tan(np.deg2rad(self.aperture_deg) / 2)
        return self.path.start + formation_offsets(self.layout, half_side=d0, gamma=self.gamma)

    def run(self, progress: ProgressCallback | None = None) -> GridResult:
        """Simulate (rendezvous, then mission until the path's end or max_time); the trace."""
        n, dt = self.layout.n_agents, self.ts
        tan_half = np.tan(np.deg2rad(self.aperture_deg) / 2)
        grid0 = self.grid_at_start()
        start_xy = grid0 if self.rendezvous_start is None else np.asarray(self.rendezvous_start)
        pos = np.column_stack([start_xy, np.full(n, self.z0)])
        vel = np.zeros((n, 3))
        rec: dict[str, list] = {k: [] for k in ("pos", "vel", "u", "ref", "b", "carrot")}
        report_every = max(1, int(round(1.0 / dt)))
        horizon = self.max_time

        def measure(carrot: np.ndarray) -> np.ndarray:
            b = self.field(pos[:, 0], pos[:, 1])
            rec["pos"].append(pos.copy())
            rec["vel"].append(vel.copy())
            rec["b"].append(b)
            rec["carrot"].append(carrot)
            return b

        def step(ref: np.ndarray) -> None:
            nonlocal pos, vel
            u = bounded_velocity_control(pos, vel, ref, kp=self.kp, kd=self.kd, m=self.m)
            pos = pos + vel * dt + 0.5 * dt * dt * u
            vel = vel + u * dt
            rec["u"].append(u)
            rec["ref"].append(ref)
            k = len(rec["u"])
            if progress is not None and k % report_every == 0:
                progress(min(k * dt, horizon), horizon)

        converged = True
        if self.rendezvous_start is not None:
            longest = float(np.linalg.norm(grid0 - start_xy, axis=1).max())
            ramp_s = longest / self.rendezvous_speed
            horizon += ramp_s
            tol = self.rendezvous_tolerance
            converged = False
            for k in range(int(np.ceil((ramp_s + self.rendezvous_settle_s) / dt))):
                measure(self.path.start)
                at_cells = np.abs(pos[:, :2] - grid0).max() <= tol and np.abs(vel).max() <= tol
                if k * dt >= ramp_s and at_cells:
                    converged = True
                    break
                xy = rendezvous_reference(
                    start_xy, grid0, (k + 1) * dt, speed_mps=self.rendezvous_speed
                )
                step(np.column_stack([xy, np.full(n, self.z0)]))
            else:
                measure(self.path.start)
            # The last rendezvous sample is the first mission sample.
            for key in ("pos", "vel", "b", "carrot"):
                rec[key].pop()
        mission_start = len(rec["pos"])

        steps = int(round(self.max_time / dt))
        sigma = np.minimum(dt * self.path_speed * np.arange(steps + 2), self.path.length)
        carrots = self.path.point(sigma)
        complete = False
        for k in range(steps):
            b = measure(carrots[k])
            z_ref = reference_altitude(
                b,
                b_min=self.b_range[0],
                b_max=self.b_range[1],
                z_min=self.z_range[0],
                z_max=self.z_range[1],
            )
            xy_ref = grid_references(
                self.layout,
                pos[:, :2],
                tan_half * pos[:, 2],
                carrots[k + 1],
                gamma=self.gamma,
                corner_rule=self.corner_rule,
            )
            step(np.column_stack([xy_ref, z_ref]))
            if sigma[k + 1] >= self.path.length and (
                np.linalg.norm(pos[0, :2] - self.path.end) <= self.goal_tolerance
            ):
                complete = True
                break
        measure(carrots[min(k + 1, steps)] if steps else carrots[0])

        return GridResult(
            time=dt * np.arange(len(rec["pos"])),
            positions=np.array(rec["pos"]),
            velocities=np.array(rec["vel"]),
            inputs=np.array(rec["u"]).reshape(-1, n, 3),
            references=np.array(rec["ref"]).reshape(-1, n, 3),
            bandwidth=np.array(rec["b"]),
            path_ref=np.array(rec["carrot"]),
            cells=self.layout.cells.copy(),
            path_xy=self.path.xy[np.linspace(0, len(self.path.xy) - 1, 1000).astype(int)],
            area_bounds=np.array(self.area_bounds, dtype=float),
            bandwidth_grid=self.field.values,
            rendezvous_start=np.asarray(start_xy, dtype=float),
            ts_s=dt,
            aperture_deg=self.aperture_deg,
            r_safe_m=self.r_safe,
            m_mps=self.m,
            gamma_m=self.gamma,
            mission_start=mission_start,
            rendezvous_converged=converged,
            mission_complete=complete,
        )
