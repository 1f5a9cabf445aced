"""Where a plan's runs execute: local processes, or a Dask cluster on other machines.

Both are a `concurrent.futures.Executor` handed to `engine.run_plan`, so the plan, the
records and the resume logic do not depend on where runs go. Every bad choice (an unknown
engine, `--jobs 0`, a cluster that does not answer) is a one-line ConfigError raised before
any run starts; a cluster that does not answer is given up within twice `CONNECT_TIMEOUT_S`
(the TCP connection, then the scheduler's answer).
"""

from __future__ import annotations

import asyncio
import multiprocessing
import os
import shutil
import signal
import socket
import sys
import tempfile
import time
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager
from urllib.parse import urlsplit

from mascot.errors import ConfigError

__all__ = ["CONNECT_TIMEOUT_S", "ENGINES", "open_executor"]

ENGINES = ("local", "dask")
# Seconds to reach a Dask scheduler: the TCP connection, then its answer to `identity`. Twice
# this, plus mascot's start-up, stays under the 10 s in which a dead address must be reported.
CONNECT_TIMEOUT_S = 3.0
STOP_GRACE_S = 2.0  # seconds an interrupted local worker has to unwind before it is killed


@contextmanager
def open_executor(
    engine: str = "local", *, jobs: int = 2, address: str | None = None
) -> Iterator[Executor | None]:
    """The executor of `engine`, open for the `with` block and shut down after it.

    "local": `jobs` processes (None, i.e. in this process, when jobs == 1). "dask": the
    executor of a `distributed.Client` connected to the scheduler at `address`
    (tcp://HOST:PORT); needs the optional extra mascot[dask]. If the block is interrupted,
    local workers are stopped at once and a cluster's pending runs are cancelled.
    """
    if engine not in ENGINES:
        raise ConfigError(f"--engine: {engine!r} is not an engine; allowed: {', '.join(ENGINES)}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ConfigError(f"--jobs: must be a whole number >= 1 (got {jobs!r})")
    if engine == "local":
        if address is not None:
            raise ConfigError("--address: only with --engine dask (the local engine uses --jobs)")
        with _local(jobs) as executor:
            yield executor
        return
    if address is None:
        raise ConfigError("--engine dask: needs --address tcp://HOST:PORT of a Dask scheduler")
    client = _connect(address)
    executor = client.get_executor(pure=False)  # every submission runs (no result cache)
    try:
        yield executor
    finally:
        executor.shutdown(wait=False)  # cancels what is still pending
        client.close()


class _Stop(BaseException):
    """SIGINT or SIGTERM in a worker while it runs: unwinds the run (removing its temporary
    folder), then the worker exits; an Exception would be recorded as the run's error."""


_busy = False  # in a worker: whether it is inside a run


def _on_signal(signum: int, _frame) -> None:
    if _busy:
        raise _Stop(signum)
    os._exit(128 + signum)


def _worker_init(tmp_root: str) -> None:
    """In each local worker: stop at once on a signal (the pool would otherwise take the next
    queued run), and keep temporary folders under the study's own root."""
    tempfile.tempdir = tmp_root
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _on_signal)


def _guarded(fn, *args):
    global _busy
    _busy = True
    try:
        return fn(*args)
    except _Stop as stop:
        os._exit(128 + stop.args[0])
    finally:
        _busy = False


class _Pool(ProcessPoolExecutor):
    """A process pool whose workers run every task through `_guarded`."""

    def submit(self, fn, /, *args, **kwargs):
        return super().submit(_guarded, fn, *args, **kwargs)

    def workers(self) -> list[multiprocessing.Process]:
        """This pool's processes (not every child of the caller's)."""
        return list((self._processes or {}).values())


@contextmanager
def _local(jobs: int) -> Iterator[Executor | None]:
    if jobs == 1:
        yield None
        return
    tmp_root = tempfile.mkdtemp(prefix="mascot-study-")
    # A process that has loaded JAX (the crazyflow plant, built by a check) runs threads that a
    # fork would copy mid-work (a deadlock): its workers start fresh instead.
    context = multiprocessing.get_context("spawn" if "jax" in sys.modules else None)
    pool = _Pool(
        max_workers=jobs, mp_context=context, initializer=_worker_init, initargs=(tmp_root,)
    )
    try:
        yield pool
    except BaseException:
        # Interrupted: stop the workers now instead of waiting for their current runs; one
        # inside compiled code past the grace period is killed (its files go with tmp_root).
        workers = pool.workers()
        for child in workers:
            child.terminate()
        deadline = time.monotonic() + STOP_GRACE_S
        for child in workers:
            child.join(max(0.0, deadline - time.monotonic()))
            if child.is_alive():
                child.kill()
        raise
    finally:
        pool.shutdown(cancel_futures=True)
        shutil.rmtree(tmp_root, ignore_errors=True)


def _host_port(address: str) -> tuple[str, int]:
    parts = urlsplit(address)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme != "tcp" or not parts.hostname or port is None or parts.path:
        raise ConfigError(f"--address {address}: expected tcp://HOST:PORT of a Dask scheduler")
    return parts.hostname, port


async def _identity(address: str) -> dict:
    from distributed.comm import connect

    comm = await connect(address, timeout=CONNECT_TIMEOUT_S)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def _connect(address: str):
    """A `distributed.Client` on a scheduler that answered, or a one-line ConfigError.

    The scheduler is asked who it is before the client is made: a `Client` that fails to
    start leaves a closing loop behind that blocks the exit and prints a traceback.
    """
    try:
        import distributed
    except ImportError:
        raise ConfigError(
            "--engine dask: the Dask extra is not installed (install mascot[dask])"
        ) from None
    host, port = _host_port(address)
    where = f"--engine dask --address {address}"
    try:
        socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as err:
        why = (
            f"no answer within {CONNECT_TIMEOUT_S:g} s"
            if isinstance(err, TimeoutError)
            else (err.strerror or type(err).__name__)
        )
        raise ConfigError(f"{where}: no Dask scheduler answers ({why})") from None
    try:
        who = asyncio.run(asyncio.wait_for(_identity(address), CONNECT_TIMEOUT_S))
    except Exception:
        who = None
    if not isinstance(who, dict) or who.get("type") != "Scheduler":
        raise ConfigError(
            f"{where}: something answers there but not a Dask scheduler within "
            f"{CONNECT_TIMEOUT_S:g} s"
        )
    if not who.get("workers"):
        raise ConfigError(
            f"{where}: the scheduler has no workers; start some with `dask worker {address}`"
        )
    return distributed.Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
