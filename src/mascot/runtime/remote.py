"""Agents in processes of their own, over Zenoh (the extra `mascot[zenoh]`): the agent side
(`serve_agent`) and the world's stand-in for it (`RemoteAgent`, an `Agent`).

The world process runs the lockstep executor as in one process; each of its agents is a
`RemoteAgent` that forwards the agent calls (`reset`, `schedule`, `step`) as Zenoh queries to
the agent's process, which answers them with the real agent. So the agents' code, their seeds,
the order of their calls and the transport between them are those of `mascot run`, and a
lockstep run over Zenoh gives the same result (`tests/integration/test_launch.py`). Keys, for
a swarm named S:

- `mascot/S/<i>/call`: agent i's queryable (the calls; payloads pickled: processes of one
  trusted run, loopback or a private network);
- `mascot/S/<i>/alive`: agent i's liveliness token (the world waits for every one before the
  first step);
- `mascot/S/world/alive`: the world's token: an agent whose world is gone stops by itself.

Zenoh sessions are opened in each process after it starts (a session does not survive fork),
in peer mode with multicast scouting off: the world listens on one endpoint, the agents
connect to it.
"""

from __future__ import annotations

import json
import pickle
import threading
import time
from typing import Any

from mascot.runtime.agent import Agent, Schedule, StepContext, StepOutput
from mascot.runtime.messages import Message

__all__ = [
    "EXTRA_HINT",
    "RemoteAgent",
    "alive_key",
    "call_key",
    "open_session",
    "serve_agent",
    "wait_alive",
    "world_key",
]

EXTRA_HINT = "zenoh is not installed: pip install 'mascot[zenoh]'"
CALL_TIMEOUT_S = 60.0  # one call: an NMPC build on the first step fits well within it
WORLD_CHECK_S = 1.0  # how often an agent checks that its world is still there
CONNECT_TIMEOUT_S = 5.0


def _zenoh():
    try:
        import zenoh
    except ImportError as exc:
        raise ImportError(EXTRA_HINT) from exc
    return zenoh


def open_session(*, listen: str | None = None, connect: str | None = None):
    """A peer-mode Zenoh session on explicit endpoints (no multicast scouting); ConnectionError
    naming the option if the endpoint cannot be listened on or reached."""
    zenoh = _zenoh()
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("scouting/multicast/enabled", "false")
    if listen:
        config.insert_json5("listen/endpoints", json.dumps([listen]))
    if connect:
        config.insert_json5("connect/endpoints", json.dumps([connect]))
        # an endpoint nobody answers on is an error, not a wait forever
        config.insert_json5("connect/timeout_ms", str(int(CONNECT_TIMEOUT_S * 1000)))
        config.insert_json5("connect/exit_on_failure", "true")
    try:
        return zenoh.open(config)
    except zenoh.ZError as exc:
        where = f"--connect: cannot reach {connect}" if connect else f"--port: {listen}"
        raise ConnectionError(f"{where} ({str(exc).split(' at ')[0]})") from None


def call_key(swarm: str, i: int) -> str:
    return f"mascot/{swarm}/{i}/call"


def alive_key(swarm: str, i: int) -> str:
    return f"mascot/{swarm}/{i}/alive"


def world_key(swarm: str) -> str:
    return f"mascot/{swarm}/world/alive"


def serve_agent(session, swarm: str, agent: Agent, stop: threading.Event) -> None:
    """Answer the world's calls to `agent` until `stop` is set (by an "exit" call), or the
    world's liveliness token is gone (its process ended without saying so)."""

    def answer(query) -> None:
        name, args = pickle.loads(query.payload.to_bytes())
        if name == "exit":
            out: Any = None
            stop.set()
        elif name == "hello":
            out = (agent.index, agent.bounds)
        else:
            out = getattr(agent, name)(*args)
        query.reply(query.key_expr, pickle.dumps(out, protocol=pickle.HIGHEST_PROTOCOL))

    queryable = session.declare_queryable(call_key(swarm, agent.index), answer)
    token = session.liveliness().declare_token(alive_key(swarm, agent.index))
    try:
        while not stop.wait(WORLD_CHECK_S):
            if not any(r.ok is not None for r in session.liveliness().get(world_key(swarm))):
                break
    finally:
        token.undeclare()
        queryable.undeclare()


class RemoteAgent:
    """Agent i of `swarm`, served by another process (`serve_agent`) on `session`'s network.
    `bytes_sent`/`bytes_received` count the calls' payloads on the wire."""

    def __init__(self, session, swarm: str, index: int) -> None:
        self.session, self.swarm, self.index = session, swarm, index
        self._querier = session.declare_querier(call_key(swarm, index), timeout=CALL_TIMEOUT_S)
        self.bytes_sent = self.bytes_received = 0
        self.call_s: dict[str, list[float]] = {}  # round-trip times by call, s
        index_back, self.bounds = self._call("hello")
        if index_back != index:
            raise RuntimeError(f"agent {index} answered as agent {index_back}")

    def _call(self, name: str, *args: Any) -> Any:
        payload = pickle.dumps((name, args), protocol=pickle.HIGHEST_PROTOCOL)
        self.bytes_sent += len(payload)
        start = time.perf_counter()
        for reply in self._querier.get(payload=payload):
            if reply.ok is None:
                raise RuntimeError(f"agent {self.index}: {reply.err.payload.to_string()}")
            data = reply.ok.payload.to_bytes()
            self.call_s.setdefault(name, []).append(time.perf_counter() - start)
            self.bytes_received += len(data)
            return pickle.loads(data)
        raise TimeoutError(f"agent {self.index} did not answer {name} within {CALL_TIMEOUT_S} s")

    def reset(self, seed: int) -> None:
        self._call("reset", seed)

    def schedule(self, k: int) -> Schedule:
        return self._call("schedule", k)

    def step(self, ctx: StepContext, measurement: Any, inbox: list[Message]) -> StepOutput:
        return self._call("step", ctx, measurement, inbox)

    def exit(self) -> None:
        """Tell the agent's process to stop serving (it then exits by itself)."""
        self._call("exit")
        self._querier.undeclare()


def wait_alive(session, swarm: str, n: int, timeout_s: float) -> set[int]:
    """The indices of the agents of `swarm` whose liveliness tokens are up, waiting up to
    `timeout_s` for all n."""
    deadline = time.monotonic() + timeout_s
    alive: set[int] = set()
    while time.monotonic() < deadline:
        alive = set()
        for reply in session.liveliness().get(f"mascot/{swarm}/*/alive", timeout=1.0):
            who = str(reply.ok.key_expr).split("/")[-2] if reply.ok is not None else ""
            if who.isdigit():  # not the world's own token
                alive.add(int(who))
        if len(alive) == n:
            return alive
        time.sleep(0.05)
    return alive
