"""The few math operations that code written once for NumPy arrays and CasADi symbols needs.

Code in component form (each quantity a NumPy array over the drones, or a CasADi SX scalar)
takes one of these namespaces as `xp`: the NumPy one runs and tests it directly, the CasADi
one traces it into a compiled function (`runtime.quadrotor`). Only what differs between the
two is here; arithmetic is Python's own.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

__all__ = ["NUMPY", "casadi_ops"]

NUMPY = SimpleNamespace(
    sin=np.sin,
    cos=np.cos,
    atan=np.arctan,
    atan2=np.arctan2,
    sqrt=np.sqrt,
    fabs=np.abs,
    fmin=np.minimum,
    fmax=np.maximum,
    where=np.where,  # where(condition, if_true, if_false)
)


def casadi_ops() -> SimpleNamespace:
    """The same operations on CasADi symbols (imported here: casadi loads in ~0.3 s)."""
    import casadi as ca

    return SimpleNamespace(
        sin=ca.sin,
        cos=ca.cos,
        atan=ca.atan,
        atan2=ca.atan2,
        sqrt=ca.sqrt,
        fabs=ca.fabs,
        fmin=ca.fmin,
        fmax=ca.fmax,
        where=ca.if_else,
    )
