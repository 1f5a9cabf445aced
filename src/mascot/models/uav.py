"""UAV kinematic models used by the swarm controllers.

Dynamics follow the project convention `f(x, u, *, params)`: pure functions with keyword-only
parameters, a NumPy version for simulation and a CasADi twin for NMPC prediction.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["single_integrator_step", "single_integrator_step_casadi"]


def single_integrator_step(s: np.ndarray, u: np.ndarray, *, ts: float) -> np.ndarray:
    """Discrete 3D single integrator, Eq. (4.1): s(k+1) = s(k) + Ts u(k).

    Parameters
    ----------
    s : (..., 3) m, positions (x, y, z)
    u : (..., 3) m/s, velocity inputs held over the sample
    ts : s, sampling time
    """
    return np.asarray(s, dtype=float) + ts * np.asarray(u, dtype=float)


def single_integrator_step_casadi(s: ca.SX | ca.MX, u: ca.SX | ca.MX, *, ts: float):
    """CasADi twin of `single_integrator_step` (same equation, symbolic)."""
    return s + ts * u
