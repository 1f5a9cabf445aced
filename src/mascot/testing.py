"""Public conformance checks for plug-ins (models, NMPC backends), reusable by later chapters.

Each check raises AssertionError with a message saying what disagreed and by how much.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from mascot.controllers.nmpc import NlpProblem, NmpcSolver

__all__ = ["check_casadi_twin", "check_backends_agree"]


def check_casadi_twin(
    f_numpy: Callable[..., np.ndarray],
    f_casadi: Callable[..., object],
    shapes: tuple[int, int],
    *,
    rng: np.random.Generator,
    samples: int = 20,
    scale: float = 10.0,
    atol: float = 1e-10,
    **params: object,
) -> None:
    """A model's NumPy and CasADi versions agree on random (x, u) of `shapes` = (n_x, n_u)."""
    n_x, n_u = shapes
    x, u = ca.SX.sym("x", n_x), ca.SX.sym("u", n_u)
    fun = ca.Function("twin", [x, u], [f_casadi(x, u, **params)])
    for _ in range(samples):
        xv, uv = rng.uniform(-scale, scale, n_x), rng.uniform(-scale, scale, n_u)
        sym = np.asarray(fun(xv, uv), dtype=float).ravel()
        num = np.asarray(f_numpy(xv, uv, **params), dtype=float).ravel()
        err = np.max(np.abs(sym - num))
        assert err <= atol, f"NumPy and CasADi models differ by {err:.3g} at x={xv}, u={uv}"


def check_backends_agree(
    problem: NlpProblem,
    make: Callable[[NlpProblem], NmpcSolver],
    reference: Callable[[NlpProblem], NmpcSolver],
    w0: np.ndarray,
    p: np.ndarray,
    *,
    iterations: int = 30,
    atol: float = 1e-4,
) -> np.ndarray:
    """An iterative backend (`make`), restarted from its own output, converges to the solution
    of the `reference` backend on the same problem and parameters. Returns that solution."""
    solver, ref = make(problem), reference(problem)
    w = np.asarray(w0, dtype=float)
    for _ in range(iterations):
        result = solver.solve(w, p)
        assert result.success, f"backend failed: {result.status}"
        w = result.w
    exact = ref.solve(np.asarray(w0, dtype=float), p)
    assert exact.success, f"reference backend failed: {exact.status}"
    err = np.max(np.abs(w - exact.w))
    assert err <= atol, f"backends disagree by {err:.3g} (> {atol})"
    return exact.w
