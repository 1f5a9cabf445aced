"""One solver API and one fallback policy for every MPC of mascot (ch. 4, 5 and 6).

An `Mpc` solves a `StageOcp` on the backend a scenario names (`nmpc.backend`): "rti" (an SQP
real-time iteration on the condensed problem, CasADi + a dense QP), "exact" (IPOPT to
convergence) or "acados" (SQP-RTI + HPIPM, optional extra). Its API is the same for every
system: `reset()`, `solve(x0, stage_params)` from the measured (augmented) state and the stage
parameters, returning the `OcpSolution` with its status and whether it is a fallback, and
`applied(u)` when the agent changed the command it sends (a safety filter, a saturation).

The fallback policy, written once: a failed solve (the backend's status, or a non-finite
iterate) is never fatal. The agent first flies its previous plan shifted one stage, as long as
that plan has inputs left (the control horizon); after that many failures in a row it brakes
towards `hold` (the input that holds the vehicle: zero velocity), no faster than `rate` per
step where the problem bounds the input rate. Each agent reports its failures (`solver_failed`
in its info), the metrics count them (`solver_failures`) and the mission warns once per run.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Literal, Protocol

import casadi as ca
import numpy as np

from mascot.controllers.ocp import OcpSolution, OcpSolver, StageOcp
from mascot.controllers.qp import QpName
from mascot.errors import ConfigError

__all__ = ["Mpc", "MpcBackend", "OcpBackend", "make_backend", "require_backend"]

MpcBackend = Literal["rti", "exact", "acados"]


class OcpBackend(Protocol):
    """What a backend of a `StageOcp` gives (`OcpSolver`, `AcadosOcpBackend`): on a failed
    solve, the previous solution shifted one stage, with success False."""

    def reset(self) -> None: ...

    def solve(self, x0: np.ndarray, stage_params: np.ndarray) -> OcpSolution: ...


def require_backend(backend: MpcBackend, key: str = "nmpc.backend") -> None:
    """ConfigError naming `key`, saying how to install it, unless `backend` can run here (the
    check a scenario gets before its run starts; only acados is optional)."""
    if backend != "acados":
        return
    from mascot.controllers.acados_backend import require_acados

    try:
        require_acados()
    except ImportError as exc:
        raise ConfigError(f"{key}: {exc}") from None


def make_backend(
    ocp: StageOcp,
    backend: MpcBackend,
    *,
    qp: QpName = "daqp",
    states: bool = True,
    levenberg_marquardt: float = 0.0,
) -> OcpBackend:
    """The solver of `ocp` on `backend` ("acados" needs the extra mascot[acados]); `states`:
    whether the solutions carry their predicted states; `levenberg_marquardt`: the proximal
    damping of the real-time iteration (rti and acados; exact converges without it)."""
    if backend == "acados":
        from mascot.controllers.acados_backend import AcadosOcpBackend

        return AcadosOcpBackend(ocp, levenberg_marquardt=levenberg_marquardt)
    return OcpSolver(ocp, backend, qp=qp, states=states, levenberg_marquardt=levenberg_marquardt)


class Mpc:
    """A `StageOcp` on a backend, with the fallback policy of the module docstring.

    hold (n_u,): the input braking tends to (default zeros); rate (n_u,): the most it may
    change per step while braking (None: no rate bound, hold at once); states: whether the
    solutions carry their predicted states (a braking fallback always does).
    """

    def __init__(
        self,
        ocp: StageOcp,
        backend: MpcBackend = "rti",
        *,
        qp: QpName = "daqp",
        hold: np.ndarray | None = None,
        rate: np.ndarray | None = None,
        states: bool = True,
        levenberg_marquardt: float = 0.0,
    ) -> None:
        self.ocp = ocp
        self.backend = make_backend(
            ocp, backend, qp=qp, states=states, levenberg_marquardt=levenberg_marquardt
        )
        self.hold = np.zeros(ocp.n_u) if hold is None else np.asarray(hold, dtype=float)
        self.rate = None if rate is None else np.asarray(rate, dtype=float)
        self._simulate = ca.Function("F", [ocp.x, ocp.u], [ocp.x_next]).mapaccum(ocp.horizon)
        self.reset()

    def reset(self) -> None:
        """Forget the warm start, the failures and the last input (at rest)."""
        self.backend.reset()
        self.failures_in_a_row = 0
        self._u_last = self.hold.copy()

    def applied(self, u: np.ndarray) -> None:
        """The input the agent actually applied (the next braking starts from it)."""
        self._u_last[: len(u)] = u

    def solve(self, x0: np.ndarray, stage_params: np.ndarray) -> OcpSolution:
        """Solve from x0 (n_x,) with stage parameters (H+1, n_p); on a failure, the fallback
        (its `success` False)."""
        sol = self.backend.solve(x0, stage_params)
        if sol.success:
            self.failures_in_a_row = 0
        else:
            self.failures_in_a_row += 1
            if self.failures_in_a_row >= self.ocp.n_c:  # the previous plan is used up
                sol = self._brake(np.asarray(x0, dtype=float), sol)
        self._u_last = np.array(sol.inputs[0], dtype=float)
        return sol

    def _brake(self, x0: np.ndarray, sol: OcpSolution) -> OcpSolution:
        """Inputs that go from the last one to `hold` at the rate bound, and their states."""
        inputs = np.empty((self.ocp.horizon, self.ocp.n_u))
        u = self._u_last
        for k in range(self.ocp.horizon):
            step = self.hold - u
            if self.rate is not None:
                step = np.clip(step, -self.rate, self.rate)
            u = u + step
            inputs[k] = u
        states = np.asarray(self._simulate(x0, inputs.T), dtype=float).T
        return replace(
            sol, inputs=inputs, states=np.vstack([x0, states]), status=f"{sol.status}; braking"
        )
