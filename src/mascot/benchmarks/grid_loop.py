"""The ch. 7 grid mission as one vectorised loop: every agent's reference (7.3)-(7.26) and law
(7.27) computed at once with NumPy, no agents, no messages. It flies the same law as the agent
mission (`systems.grid`: the same references from the same states, the same altitude map and
field, the same integrator), so `mascot bench` can time the agent runtime against it in the same
run; nothing else uses it. A grid that starts in formation (no rendezvous) only.
"""

from __future__ import annotations

import numpy as np

from mascot.controllers.bounded_velocity import bounded_velocity_control
from mascot.models.dynamics import DoubleIntegrator
from mascot.planners.grid_formation import GridLayout
from mascot.swarm.world import build_field
from mascot.systems.grid.build import grid_plan
from mascot.systems.grid.schema import SwarmGridScenario

__all__ = ["grid_references", "vectorised_grid_mission"]


def grid_references(
    layout: GridLayout,
    xy: np.ndarray,
    half_sides: np.ndarray,
    leader_ref: np.ndarray,
    *,
    gamma: float,
    corner_rule: str,
) -> np.ndarray:
    """(N, 2) m, every agent's planar reference at once: `planners.grid_formation.
    grid_reference` on arrays (xy (N, 2) m, half sides (N,) m, the leader's reference (2,) m)."""
    d = half_sides
    sx, sy, h, v = layout.sx, layout.sy, layout.h, layout.v
    hx, hy, dh = xy[h, 0] * sx, xy[h, 1] * sy, d[h]  # mirrored; garbage where h == -1 (masked)
    vx, vy, dv = xy[v, 0] * sx, xy[v, 1] * sy, d[v]
    step = d - gamma
    ref_x = np.where(sx != 0, hx + dh + step, 0.0)  # axis agents, (7.3)-(7.10)
    ref_y = np.where(sy != 0, vy + dv + step, 0.0)
    depth = np.minimum(dh + dv - np.abs(hx - vx), dh + dv - np.abs(hy - vy))
    if corner_rule == "thesis" or gamma == 0:
        w = (depth > 0).astype(float)
    else:
        w = np.minimum(np.maximum(depth, 0.0), gamma) / gamma
    ax, bx, ay, by = hx + dh, vx - dv, hy - dh, vy + dv
    cx = w * np.maximum(ax, bx) + (1 - w) * np.minimum(ax, bx)
    cy = w * np.maximum(ay, by) + (1 - w) * np.minimum(ay, by)
    quadrant = (sx != 0) & (sy != 0)
    out = np.empty_like(xy)
    out[:, 0] = np.where(sx != 0, sx * np.where(quadrant, cx + step, ref_x), leader_ref[0])
    out[:, 1] = np.where(sy != 0, sy * np.where(quadrant, cy + step, ref_y), leader_ref[1])
    out[0] = leader_ref
    return out


def vectorised_grid_mission(sc: SwarmGridScenario) -> np.ndarray:
    """Positions (T+1, N, 3) m of the scenario's mission (its grid start, until the path's end
    or `simulation.max_time_s`), as the agent mission flies it."""
    plan = grid_plan(sc)
    if plan.rendezvous_start is not None:
        raise ValueError("the vectorised baseline flies a grid that starts in formation")
    field, altitude, model = build_field(sc), plan.altitude, DoubleIntegrator(plan.ts)
    steps, n = plan.mission_steps, plan.layout.n_agents
    sigma = np.minimum(plan.ts * plan.path_speed * np.arange(steps + 2), plan.path.length)
    carrots = plan.path.point(sigma)
    x = np.column_stack([plan.start(), np.zeros((n, 3))])
    states = [x]
    ref = np.empty((n, 3))
    for k in range(steps):
        pos, vel = x[:, :3], x[:, 3:]
        ref[:, :2] = grid_references(
            plan.layout, pos[:, :2], plan.tan_half * pos[:, 2], carrots[k + 1],
            gamma=plan.gamma, corner_rule=plan.corner_rule,
        )  # fmt: skip
        ref[:, 2] = altitude.over(field(pos[:, 0], pos[:, 1]))
        u = bounded_velocity_control(pos, vel, ref, kp=plan.kp, kd=plan.kd, m=plan.m)
        x = model.step(x, u)
        states.append(x)
        if sigma[k + 1] >= plan.path.length and (
            np.linalg.norm(x[0, :2] - plan.path.end) <= plan.goal_tolerance
        ):
            break
    return np.array(states)[:, :, :3]
