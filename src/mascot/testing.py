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
from mascot.seeds import child_seeds
from mascot.swarm.mission import Mission

__all__ = ["check_agent", "check_backends_agree", "check_casadi_twin", "check_mission_agents"]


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


def _check_command(agent: Agent, command, where: str) -> None:
    u = np.asarray(command, dtype=float)
    lo, hi = (np.asarray(b, dtype=float) for b in agent.bounds)
    assert u.shape == lo.shape and np.all(np.isfinite(u)), f"{where}: command {u} is not finite"
    assert np.all((u >= lo) & (u <= hi)), f"{where}: command {u} leaves the bounds [{lo}, {hi}]"


def _replay(agent: Agent, calls: list[Call], seed: int, inboxes=None) -> list[tuple]:
    """Step a reset agent on the recorded calls (with `inboxes` instead of the recorded ones,
    if given), checking its schedule, its messages and its commands' bounds as it goes."""
    agent.reset(seed)
    out = []
    for k, call in enumerate(calls):
        ctx = call.ctx
        where = f"call {k} (step {ctx.k}, round {ctx.round})"
        # Fresh copies through the wire format: the agent holds nothing of the sender's.
        inbox = [decode(m.encode()) for m in (call.inbox if inboxes is None else inboxes[k])]
        step = agent.step(ctx, call.measurement, inbox)
        schedule = agent.schedule(ctx.k)
        assert ctx.round < len(schedule), f"{where}: the agent declares {len(schedule)} rounds"
        for post in step.outbox:
            _check_encodable(post.message, where)
            assert type(post.message) in schedule[ctx.round], (
                f"{where}: posts a {type(post.message).__name__}, which its schedule does not "
                "declare for the round"
            )
        last = ctx.round == len(schedule) - 1
        assert (step.command is not None) == last, f"{where}: " + (
            "no command in its last round" if last else "a command before its last round"
        )
        if last:
            _check_command(agent, step.command, where)
        out.append((step.command, [p.message for p in step.outbox]))
    return out


def _faults(calls: list[Call], rng: np.random.Generator) -> dict[str, list[list[Message]]]:
    """The recorded inboxes, degraded the ways a real network degrades them."""
    empty = [[] for _ in calls]
    dropped = [[m for m in c.inbox if rng.random() >= 0.5] for c in calls]
    duplicated = [[m for m in c.inbox for _ in (0, 1)] for c in calls]
    reordered = [list(reversed(c.inbox)) for c in calls]
    late: list[list[Message]] = [[] for _ in calls]  # some copies one call later, behind newer
    for k, c in enumerate(calls):
        for m in c.inbox:
            late[min(k + 1, len(calls) - 1) if rng.random() < 0.3 else k].append(m)
    return {
        "an empty inbox": empty,
        "half of every inbox dropped": dropped,
        "every message duplicated": duplicated,
        "every inbox reversed": reordered,
        "messages arriving a call late": late,
    }


def check_agent(make_agent: Callable[[], Agent], calls: list[Call], *, seed: int) -> None:
    """An agent is a function of its measurements and inbox alone, keeps to its schedule, and
    decides with whatever has arrived.

    `calls` are an agent's recorded `step` calls (`LockstepExecutor.run(record_calls=...)`)
    and `seed` the one it was reset with (`mascot.seeds.child_seeds(run_seed, N)[index]`).

    1. Two fresh agents from `make_agent`, stepped on the recorded measurements and inboxes
       alone (no plant, no executor, no other agent), must give the recorded commands and
       outboxes bit for bit, and every message they post must be a registered type whose
       encoding has `nbytes` bytes and round-trips.
    2. Stepped on the same calls with degraded inboxes (empty; half dropped; every message
       duplicated; reversed; some arriving a call late), as Gymnasium's `check_env` probes an
       environment's edge cases, a fresh agent must not raise, must keep to its declared
       schedule (the message types of each round, a command in its last round only), and
       every command must be finite and within `agent.bounds`.
    """
    assert calls, "no recorded calls to replay"
    first = _replay(make_agent(), calls, seed)
    second = _replay(make_agent(), calls, seed)
    for k, (call, a, b) in enumerate(zip(calls, first, second, strict=True)):
        where = f"call {k} (step {call.ctx.k}, round {call.ctx.round})"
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
    for fault, inboxes in _faults(calls, np.random.default_rng(seed)).items():
        try:
            _replay(make_agent(), calls, seed, inboxes)
        except AssertionError as err:
            raise AssertionError(f"with {fault}: {err}") from None
        except Exception as err:
            raise AssertionError(
                f"with {fault}: the agent raised {type(err).__name__}: {err}"
            ) from err


def check_mission_agents(make_mission: Callable[[], Mission]) -> None:
    """`check_agent` for every agent of a mission: one run of `make_mission()` records every
    agent's calls, and each agent is checked against a fresh mission's copy of it (reset with
    the seed the executor gave it)."""
    mission = make_mission()
    n = len(mission.agents)
    _, trace = mission.run_with_trace(record_calls=range(n))
    assert len(trace.states) > 2, "the mission ended before two steps: nothing to check"
    for i, seed in enumerate(child_seeds(mission.seed, n)):
        try:
            check_agent(lambda i=i: make_mission().agents[i], trace.calls[i], seed=seed)
        except AssertionError as err:
            raise AssertionError(f"agent {i}: {err}") from None
