"""Closed loop of the leader-follower coverage swarm on a predefined path (thesis ch. 4).

Each sample, every agent measures the bandwidth below it (-> its reference altitude, Eq. (4.19)),
the swarm state (tracking / recovery, Sec. 4.3) is updated from the actuation-graph neighbours'
footprints, and every agent solves its own NMPC with the other agents' predictions broadcast at
the previous sample (a synchronous, Jacobi-type distributed scheme). Each agent's command then
passes its safety filter (`controllers.safety_filter`, against the others' current positions
and last inputs), which makes (4.5) hold; the inputs are applied to the single integrators
(4.1) and the new predictions are broadcast.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mascot.controllers.coverage_nmpc import CoverageNmpc
from mascot.controllers.safety_filter import SafetyFilter
from mascot.environment.bandwidth import BandwidthField, reference_altitude
from mascot.models.uav import single_integrator_step
from mascot.planners.paths import ArcLengthPath
from mascot.simulation.results import SwarmResult

__all__ = ["SwarmMission", "detachment_ratios"]

ProgressCallback = Callable[[float, float], None]


def detachment_ratios(positions: np.ndarray, edges: np.ndarray, tan_half: float) -> np.ndarray:
    """rho_ij = ||X_i - X_j||_inf / (R_i + R_j) for each actuation edge (E, 2); shape (..., E).

    rho = 1 when the two square footprints (4.8) just stop overlapping, rho = r (the overlap
    ratio of (4.15)) at the followers' target distance.
    """
    p = np.asarray(positions)
    a, b = p[..., edges[:, 0], :], p[..., edges[:, 1], :]
    gap = np.max(np.abs(a[..., :2] - b[..., :2]), axis=-1)
    return gap / (tan_half * (a[..., 2] + b[..., 2]))


@dataclass
class SwarmMission:
    """A wired ch. 4 mission: built by `mascot.scenarios.build`, run with `run()`."""

    controllers: list[CoverageNmpc]
    path: ArcLengthPath
    path_speed: float  # m/s, speed of the leader's reference along the path
    field: BandwidthField
    initial_positions: np.ndarray  # (N, 3) m
    actuation_edges: np.ndarray  # (E, 2) agent indices
    neighbour_masks: np.ndarray  # (N, N-1): J_f neighbours of follower i among "others"
    weights: dict[str, np.ndarray]  # leader/follower x tracking/recovery weight vectors
    b_range: tuple[float, float]  # kbit/s
    z_range: tuple[float, float]  # m
    ts: float
    max_time: float
    tan_half: float
    aperture_deg: float
    r_safe: float
    enter_ratio: float
    exit_ratio: float
    area_bounds: tuple[float, float, float, float]
    safety: SafetyFilter | None = None  # every agent's filter; None flies the thesis' design
    goal_tolerance: float = 1.0  # m, leader distance to the path's end that completes it

    def _z_ref(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        b = self.field(positions[:, 0], positions[:, 1])
        z = reference_altitude(
            b,
            b_min=self.b_range[0],
            b_max=self.b_range[1],
            z_min=self.z_range[0],
            z_max=self.z_range[1],
        )
        return b, z

    def run(self, progress: ProgressCallback | None = None) -> SwarmResult:
        """Simulate until the leader reaches the path's end or `max_time`; return the trace.

        `progress(t, max_time)` is called every simulated second (for a progress bar).
        """
        n = len(self.controllers)
        n_p = self.controllers[0].n_p
        steps = int(round(self.max_time / self.ts))
        for c in self.controllers:
            c.reset()
        pos = np.array(self.initial_positions, dtype=float)
        # Before anyone has planned, every agent's prediction is "stay where I am".
        plans = np.repeat(pos[:, None, :], n_p + 1, axis=1)  # (N, Np+1, 3): s(t+1..t+Np+1)
        others_idx = [np.array([j for j in range(n) if j != i]) for i in range(n)]
        sigma, recovery = 0.0, False
        u_last = np.zeros((n, 3))  # inputs applied at the previous sample (agents start at rest)
        positions, inputs, z_refs, bws, rec, refs, solve_ms, failed = [], [], [], [], [], [], [], []
        filtered = []
        b, z_ref = self._z_ref(pos)
        positions.append(pos.copy())
        z_refs.append(z_ref)
        bws.append(b)
        refs.append(self.path.point(sigma))
        complete = False
        report_every = max(1, int(round(1.0 / self.ts)))
        for k in range(steps):
            ratios = detachment_ratios(pos, self.actuation_edges, self.tan_half)
            worst = float(ratios.max()) if ratios.size else 0.0
            recovery = worst > self.enter_ratio if not recovery else worst >= self.exit_ratio
            state = "recovery" if recovery else "tracking"
            # The other agents' broadcast plans, shifted one sample: X_j(t+1..t+Np).
            shifted = plans[:, 1:, :]
            u = np.zeros((n, 3))
            ms = np.zeros(n)
            ok = np.ones(n, dtype=bool)
            for i, ctrl in enumerate(self.controllers):
                if i == 0:
                    horizon = sigma + self.path_speed * self.ts * np.arange(1, n_p + 1)
                    p = ctrl.parameters(
                        pos[0],
                        z_ref[0],
                        self.weights[f"leader_{state}"],
                        path_ref=self.path.point(horizon),
                    )
                else:
                    p = ctrl.parameters(
                        pos[i],
                        z_ref[i],
                        self.weights[f"follower_{state}"],
                        others=shifted[others_idx[i]],
                        neighbour_mask=self.neighbour_masks[i],
                    )
                t0 = time.perf_counter()
                u[i], ok[i] = ctrl.compute(p)
                ms[i] = (time.perf_counter() - t0) * 1e3
            active = np.zeros(n, dtype=bool)
            if self.safety is not None:
                # Every agent filters against the others' positions and last inputs, not
                # their new commands (decided at the same time).
                for i, ctrl in enumerate(self.controllers):
                    j = others_idx[i]
                    u[i, :2], active[i] = self.safety.filter(
                        pos[i, :2], u_last[i, :2], u[i, :2], pos[j, :2], u_last[j, :2]
                    )
                    ctrl.applied(u[i])
            new_plans = np.stack(
                [c.predicted_states(pos[i], n_p + 1) for i, c in enumerate(self.controllers)]
            )
            pos = single_integrator_step(pos, u, ts=self.ts)
            u_last = u
            plans = new_plans
            if not recovery:  # the leader holds its path progress in recovery (J_1,S)
                sigma = min(sigma + self.path_speed * self.ts, self.path.length)
            b, z_ref = self._z_ref(pos)
            positions.append(pos.copy())
            inputs.append(u)
            z_refs.append(z_ref)
            bws.append(b)
            rec.append(recovery)
            refs.append(self.path.point(sigma))
            solve_ms.append(ms)
            failed.append(~ok)
            filtered.append(active)
            if progress is not None and (k + 1) % report_every == 0:
                progress((k + 1) * self.ts, self.max_time)
            at_end = sigma >= self.path.length
            if at_end and np.linalg.norm(pos[0, :2] - self.path.end) <= self.goal_tolerance:
                complete = True
                break
        t_count = len(positions)
        return SwarmResult(
            time=self.ts * np.arange(t_count),
            positions=np.array(positions),
            inputs=np.array(inputs).reshape(-1, n, 3),
            z_ref=np.array(z_refs),
            bandwidth=np.array(bws),
            recovery=np.array(rec, dtype=bool),
            path_ref=np.array(refs),
            solve_ms=np.array(solve_ms).reshape(-1, n),
            solver_failed=np.array(failed, dtype=bool).reshape(-1, n),
            safety_active=np.array(filtered, dtype=bool).reshape(-1, n),
            path_xy=self.path.xy[np.linspace(0, len(self.path.xy) - 1, 1000).astype(int)],
            area_bounds=np.array(self.area_bounds, dtype=float),
            bandwidth_grid=self.field.values,
            ts_s=self.ts,
            aperture_deg=self.aperture_deg,
            r_safe_m=self.r_safe,
            mission_complete=complete,
        )
