"""Public conformance checks for plug-ins (models, NMPC backends, agents), reusable by later
chapters, as Gymnasium ships `check_env`.

Each check raises AssertionError with a message saying what disagreed and by how much.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from mascot.controllers.nmpc import NlpProblem, NmpcSolver
from mascot.runtime.agent import Agent
from mascot.runtime.executor import Call
from mascot.runtime.messages import MESSAGE_TYPES, Message, decode

__all__ = ["check_agent", "check_backends_agree", "check_casadi_twin"]


def check_casadi_twin(
    model,
    *,
    rng: np.random.Generator,
    samples: int = 20,
    scale: float = 10.0,
    atol: float = 1e-10,
) -> None:
    """A model's NumPy `step` and CasADi `step_casadi` agree on random (x, u) (see
    `models.dynamics`)."""
    x, u = ca.SX.sym("x", model.n_x), ca.SX.sym("u", model.n_u)
    fun = ca.Function("twin", [x, u], [model.step_casadi(x, u)])
    for _ in range(samples):
        xv, uv = rng.uniform(-scale, scale, model.n_x), rng.uniform(-scale, scale, model.n_u)
        sym = np.asarray(fun(xv, uv), dtype=float).ravel()
        num = np.asarray(model.step(xv, uv), dtype=float).ravel()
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


def _check_encodable(message: Message, where: str) -> None:
    assert type(message) in MESSAGE_TYPES.values(), (
        f"{where}: {type(message).__name__} is not a registered message type"
    )
    data = message.encode()
    assert len(data) == message.nbytes, (
        f"{where}: {type(message).__name__} encodes to {len(data)} bytes, nbytes says "
        f"{message.nbytes}"
    )
    assert decode(data).equals(message), f"{where}: {type(message).__name__} does not round-trip"


def _replay(agent: Agent, calls: list[Call], seed: int) -> list[tuple]:
    agent.reset(seed)
    out = []
    for k, call in enumerate(calls):
        # Fresh copies through the wire format: the agent holds nothing of the sender's.
        inbox = [decode(m.encode()) for m in call.inbox]
        step = agent.step(call.t, call.measurement, inbox)
        for post in step.outbox:
            _check_encodable(post.message, f"call {k} (t = {call.t:g} s)")
        out.append((step.command, [p.message for p in step.outbox]))
    return out


def check_agent(make_agent: Callable[[], Agent], calls: list[Call], *, seed: int) -> None:
    """An agent is a function of its measurements and inbox alone.

    `calls` are an agent's recorded `step` calls (`LockstepExecutor.run(record_calls=...)`)
    and `seed` the one it was reset with (`mascot.seeds.child_seeds(run_seed, N)[index]`).
    Two fresh agents from `make_agent`, stepped on the recorded measurements and inboxes alone
    (no plant, no executor, no other agent), must give the recorded commands and outboxes bit
    for bit, and every message they post must be a registered type whose encoding has
    `nbytes` bytes and round-trips.
    """
    assert calls, "no recorded calls to replay"
    first = _replay(make_agent(), calls, seed)
    second = _replay(make_agent(), calls, seed)
    for k, (call, a, b) in enumerate(zip(calls, first, second, strict=True)):
        where = f"call {k} (t = {call.t:g} s)"
        for name, (cmd, sent) in (("replay", a), ("second replay", b)):
            same_cmd = (cmd is None and call.command is None) or (
                cmd is not None
                and call.command is not None
                and np.array_equal(np.asarray(cmd), np.asarray(call.command))
            )
            assert same_cmd, (
                f"{where}: the {name} commands {cmd}, the run commanded {call.command}: the "
                "agent depends on something besides its measurement, inbox and seed"
            )
            assert len(sent) == len(call.outbox) and all(
                m.equals(r) for m, r in zip(sent, call.outbox, strict=True)
            ), f"{where}: the {name} posts other messages than the run did"
