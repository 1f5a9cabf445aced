"""The low-level velocity loop of a quadrotor, thesis Sec. 6.6.2: a cascaded PI-PD controller
running at the plant's rate (120 Hz) that turns the NMPC's velocity command into the
normalised wrench action a in [-1, 1]^4 of `models.quadrotor`, vectorised over the swarm.

1. vertical velocity -> collective thrust: a PI on v_z (plus a feed-forward acceleration),
   with gravity and tilt compensation, T = m (g + a_z) / R_33;
2. horizontal velocity -> desired roll and pitch: a PI on (v_x, v_y) (plus feed-forward) gives
   a desired acceleration, rotated into the yaw frame and turned into the tilt that produces it
   (pitch = atan(a_x' / g), roll = -atan(a_y' / g)), each clamped to +-`tilt_max_deg`;
3. attitude -> moments: a PD on the rotation error e_R = vee(R_d^T R - R^T R_d) / 2 and the
   body rates, alpha = -omega_n^2 e_R - 2 zeta omega_n omega with omega_n = 2 pi
   `attitude_bandwidth_hz` (3 Hz in the thesis: the moment scale M_s bounds the angular
   acceleration to M_s / J_xx = 14 rad/s^2, and a faster PD would only saturate, bang-bang),
   M = J alpha + omega x J omega, yaw held at 0.

The horizontal and vertical gains default to kp = 1 / 0.3 s: as a first-order loop that is the
velocity lag tau = 0.3 s of the NMPC's prediction model (6.3), Table 6.2. The integrators
only integrate while their channel is not saturated (conditional integration, no wind-up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mascot.models.ops import NUMPY
from mascot.models.quadrotor import GRAVITY, QuadrotorParams

__all__ = ["CascadedVelocityLoop", "LowLevelGains"]


@dataclass(frozen=True)
class LowLevelGains:
    """horizontal_kp, vertical_kp 1/s (m/s^2 per m/s of velocity error); horizontal_ki,
    vertical_ki 1/s^2; tilt_max_deg; attitude_bandwidth_hz, attitude_damping (zeta)."""

    horizontal_kp: float = 1.0 / 0.3
    horizontal_ki: float = 0.5
    vertical_kp: float = 1.0 / 0.3
    vertical_ki: float = 0.5
    tilt_max_deg: float = 15.0
    attitude_bandwidth_hz: float = 3.0
    attitude_damping: float = 1.0


class CascadedVelocityLoop:
    """The PI-PD loop of one set of parameters and gains, in component form (as
    `models.quadrotor.Quadrotor`: each quantity an array over the drones or a CasADi symbol;
    `xp` the matching `models.ops` namespace). Its state is the integrated velocity error (3
    components, m), passed in and returned."""

    def __init__(self, params: QuadrotorParams, gains: LowLevelGains) -> None:
        self.params, self.gains = params, gains
        self._tilt = math.radians(gains.tilt_max_deg)
        wn = 2.0 * math.pi * gains.attitude_bandwidth_hz
        self._kr, self._kw = wn * wn, 2.0 * gains.attitude_damping * wn

    def tilt_and_thrust(self, x, integral, v_sp, a_ff, dt: float, xp=NUMPY):
        """Stages (i) and (ii): (thrust action a_0 in [-1, 1], desired roll, desired pitch (rad),
        integral (3)) for a rigid-body state x (13, `models.quadrotor`), the integrated
        velocity errors, velocity setpoints v_sp (3) m/s and feed-forward accelerations
        a_ff (3) m/s^2, over one period dt s."""
        g, p = self.gains, self.params
        _, _, _, vx, vy, vz, qw, qx, qy, qz = x[:10]
        err = (v_sp[0] - vx, v_sp[1] - vy, v_sp[2] - vz)
        kp = (g.horizontal_kp, g.horizontal_kp, g.vertical_kp)
        ki = (g.horizontal_ki, g.horizontal_ki, g.vertical_ki)
        acc = [kp[i] * err[i] + ki[i] * integral[i] + a_ff[i] for i in range(3)]

        # (ii) the tilt that gives the horizontal acceleration, in the yaw frame
        yaw = xp.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
        c, s = xp.cos(yaw), xp.sin(yaw)
        pitch_free = xp.atan((c * acc[0] + s * acc[1]) / GRAVITY)
        roll_free = -xp.atan((c * acc[1] - s * acc[0]) / GRAVITY)
        pitch = xp.fmin(xp.fmax(pitch_free, -self._tilt), self._tilt)
        roll = xp.fmin(xp.fmax(roll_free, -self._tilt), self._tilt)

        # (i) thrust with gravity and tilt compensation, T = m (g + a_z) / R_33
        r33 = xp.fmax(1 - 2 * (qx * qx + qy * qy), math.cos(2.0 * self._tilt))
        a0_free = 2.0 * p.mass_kg * (GRAVITY + acc[2]) / (r33 * p.max_thrust_n) - 1.0
        a0 = xp.fmin(xp.fmax(a0_free, -1.0), 1.0)

        # conditional integration: a saturated channel does not integrate (the yaw is held
        # near 0, so the yaw frame's x is pitch's channel and its y roll's)
        free = (
            xp.fabs(pitch_free) <= self._tilt,
            xp.fabs(roll_free) <= self._tilt,
            xp.fabs(a0_free) <= 1.0,
        )
        integral = tuple(integral[i] + xp.where(free[i], err[i], 0.0) * dt for i in range(3))
        return a0, roll, pitch, integral

    def __call__(self, x, integral, v_sp, a_ff, dt: float, xp=NUMPY):
        """(action (4), integral (3)): `tilt_and_thrust`, then stage (iii)."""
        p = self.params
        a0, roll, pitch, integral = self.tilt_and_thrust(x, integral, v_sp, a_ff, dt, xp)
        _, _, _, _, _, _, qw, qx, qy, qz, wx, wy, wz = x

        # (iii) attitude PD toward q_d = q_y(pitch) q_x(roll) (yaw 0): the rotation error
        # vee(R_d^T R - R^T R_d) / 2 is 2 w_e v_e of q_e = q_d^* q
        cp, sp = xp.cos(0.5 * pitch), xp.sin(0.5 * pitch)
        cr, sr = xp.cos(0.5 * roll), xp.sin(0.5 * roll)
        dw, dx, dy, dz = cp * cr, cp * sr, sp * cr, -sp * sr
        ew = dw * qw + dx * qx + dy * qy + dz * qz
        ex = dw * qx - dx * qw - dy * qz + dz * qy
        ey = dw * qy + dx * qz - dy * qw - dz * qx
        ez = dw * qz - dx * qy + dy * qx - dz * qw
        jx, jy, jz = p.inertia_kgm2
        kr, kw, ms = self._kr, self._kw, p.moment_scale_nm
        # M = J alpha + omega x J omega, alpha = -kr e_R - kw omega
        mx = jx * (-kr * 2 * ew * ex - kw * wx) + (jz - jy) * wy * wz
        my = jy * (-kr * 2 * ew * ey - kw * wy) + (jx - jz) * wz * wx
        mz = jz * (-kr * 2 * ew * ez - kw * wz) + (jy - jx) * wx * wy
        moments = [xp.fmin(xp.fmax(m / ms, -1.0), 1.0) for m in (mx, my, mz)]
        return (a0, *moments), integral
