"""`mascot launch`: a swarm run as one world process and one process per agent over Zenoh
(`runtime.remote`), writing the same run folder as `mascot run`; and `mascot agent`, one agent
process (started by `launch`, or by hand on another machine with `--connect`).

The world process (this one) builds the mission as `mascot run` does (every check first),
listens on a loopback endpoint, starts the agent processes, waits for each one's liveliness
token, and runs the lockstep executor with `RemoteAgent` stand-ins: its plant, sensors and
transport are the mission's own, so a lockstep launch equals `mascot run` for the same seed.
With `--clock realtime` the world also paces every control step to the wall clock (its
commands applied Ts after the previous step's, `runtime.plant.WallClock`) and reports the
steps that missed that deadline; the agents still answer every call, so the numbers are the
lockstep run's.
Every process exits by itself at the end, on an error, or on Ctrl-C: the agents are told to
stop, waited for, and killed past a grace period.
"""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mascot.errors import ConfigError
from mascot.run.pipeline import ProgressCallback, RunOutput, prepare_run
from mascot.run.registry import runner_for
from mascot.run.scenarios import load_scenario
from mascot.runtime.plant import WallClock

__all__ = ["Launch", "serve", "swarm_name"]

CLOCKS = ("lockstep", "realtime")
START_TIMEOUT_S = 120.0  # every agent process built its mission and declared its token
EXIT_GRACE_S = 10.0


def swarm_name(name: str) -> str:
    """A key-expression-safe name for a swarm (letters, digits, - and _)."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", name) or "swarm"


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _check_port(port: int) -> None:
    """ConfigError naming --port if a process listens on it (a port whose last connections
    linger in TIME_WAIT is free to listen on again)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            raise ConfigError(f"--port: 127.0.0.1:{port} is in use") from None


def _zenoh_or_config_error():
    from mascot.runtime import remote

    try:
        remote._zenoh()
    except ImportError as exc:
        raise ConfigError(f"launch: {exc}") from None
    return remote


class Launch:
    """A launch every check has passed (the scenario, the run folder, Zenoh, the port): `run`
    starts the processes, runs the mission over them and stops them."""

    def __init__(
        self,
        scenario: Path,
        overrides: list[str],
        out_dir: Path,
        *,
        port: int | None = None,
        overwrite: bool = False,
        plots: bool | None = None,
        clock: str = "lockstep",
    ) -> None:
        if clock not in CLOCKS:
            raise ConfigError(f"--clock: one of {', '.join(CLOCKS)}, got {clock!r}")
        self.remote = _zenoh_or_config_error()
        if port is None:
            port = _free_port()
        else:
            _check_port(port)
        self.scenario, self.overrides = scenario, list(overrides)
        sc = load_scenario(scenario, overrides)
        self.prepared = prepare_run(sc, out_dir, plots=plots, overwrite=overwrite)
        mission = self.prepared.mission
        if not hasattr(mission, "agents"):
            raise ConfigError(f"launch: {sc.kind} scenarios have no agents")
        self.clock = None
        self.proxies: list = []  # the agents' stand-ins, with their call counts, after `run`
        if clock == "realtime":
            self.clock = mission.plant = WallClock(mission.plant, mission.ts)
        self.endpoint = f"tcp/127.0.0.1:{port}"
        self.swarm = f"{swarm_name(sc.name)}-{os.getpid()}"

    @property
    def n_agents(self) -> int:
        return len(self.prepared.mission.agents)

    @property
    def horizon_s(self) -> float:
        return self.prepared.horizon_s

    def run(self, progress: ProgressCallback | None = None, stage=None) -> RunOutput:
        remote, swarm, n = self.remote, self.swarm, self.n_agents
        try:
            session = remote.open_session(listen=self.endpoint)
        except ConnectionError as exc:
            raise ConfigError(str(exc)) from None
        token = session.liveliness().declare_token(remote.world_key(swarm))
        children: list[subprocess.Popen] = []
        proxies = []
        try:
            sets = [a for o in self.overrides for a in ("--set", o)]
            for i in range(n):
                argv = [sys.executable, "-m", "mascot", "agent", "--id", str(i),
                        "--scenario", str(self.scenario), "--connect", self.endpoint,
                        "--swarm", swarm, *sets]  # fmt: skip
                # stderr to a file, not a pipe: a pipe nobody drains blocks a chatty agent
                log = tempfile.TemporaryFile()
                child = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=log)
                child.log = log
                children.append(child)
            _wait_for_agents(remote, session, swarm, n, children)
            proxies = [remote.RemoteAgent(session, swarm, i) for i in range(n)]
            self.proxies = proxies  # their call counts and times, after the run
            self.prepared.mission.agents = proxies
            return self.prepared.run(progress, stage)
        finally:
            for proxy in proxies:
                try:
                    proxy.exit()
                except Exception:  # noqa: BLE001 (an agent already gone needs no telling)
                    pass
            _stop(children)
            token.undeclare()
            session.close()


def _wait_for_agents(remote, session, swarm: str, n: int, children) -> None:
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        for i, child in enumerate(children):
            if child.poll() is not None:
                child.log.seek(0)
                err = child.log.read().decode(errors="replace").strip()
                last = err.splitlines()[-1] if err else f"exit code {child.returncode}"
                raise ConfigError(f"launch: agent {i} stopped before the run: {last}")
        if len(remote.wait_alive(session, swarm, n, timeout_s=1.0)) == n:
            return
    raise ConfigError(f"launch: not every agent was up within {START_TIMEOUT_S:g} s")


def _stop(children: list[subprocess.Popen]) -> None:
    deadline = time.monotonic() + EXIT_GRACE_S
    for child in children:
        try:
            child.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            child.terminate()
    for child in children:
        try:
            child.wait(2.0)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
        child.log.close()


def serve(scenario: Path, overrides: list[str], index: int, connect: str, swarm: str) -> None:
    """One agent's process: build the mission as the world does, serve agent `index` until
    the world says exit."""
    import threading

    remote = _zenoh_or_config_error()
    sc = load_scenario(scenario, overrides)
    mission = runner_for(sc).build(sc)
    agents = getattr(mission, "agents", None)
    if agents is None:
        raise ConfigError(f"--id: {sc.kind} scenarios have no agents")
    if not 0 <= index < len(agents):
        raise ConfigError(f"--id: must be in [0, {len(agents) - 1}] for this scenario, got {index}")
    try:
        session = remote.open_session(connect=connect)
    except ConnectionError as exc:
        raise ConfigError(str(exc)) from None
    try:
        remote.serve_agent(session, swarm, agents[index], threading.Event())
    finally:
        session.close()
