"""`mascot launch`: a swarm as a world process and one process per agent over Zenoh on
loopback. Lockstep gives the run `mascot run` gives (same seed), every process exits by itself
and leaves no port behind, and bad input is one line before any process starts."""

import importlib.util
import json
import socket
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("zenoh") is None, reason="needs the extra mascot[zenoh]"
)

# Timing is the only thing a run measures that differs from run to run (docs/scenarios.md).
TIMING = ("solve_ms", "trigger_ms", "wall_time_s", "real_time_factor")
SHORT = ("--set", "path.laps=0.1", "--no-plots", "--quiet")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def agent_processes(port: int) -> list[str]:
    """Command lines of the live processes serving agents on this port's world."""
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            argv = cmdline.read_bytes().split(b"\0")
        except OSError:
            continue
        if b"agent" in argv and f"tcp/127.0.0.1:{port}".encode() in argv:
            found.append(b" ".join(argv).decode(errors="replace"))
    return found


@pytest.mark.parametrize(
    ("n", "channel"),
    [(3, ()), (5, ()), (5, ("--set", "comm.loss=0.2", "--set", "comm.delay_steps=1"))],
    ids=["n3", "n5", "n5-lossy"],
)
def test_lockstep_over_zenoh_is_the_in_process_run(mascot_here, tmp_path, n, channel):
    """The same seed gives the same run, the channel's keys included (its loss and delay are
    drawn in the world, as in one process)."""
    port = free_port()
    sets = ("--set", f"swarm.n_agents={n}", *channel, *SHORT)
    launched = mascot_here(
        "launch", "ch6_expC_n5", *sets, "--out", "launched", "--port", str(port), cwd=tmp_path
    )
    assert launched.returncode == 0, launched.stderr
    here = mascot_here("run", "ch6_expC_n5", *sets, "--out", "here", cwd=tmp_path)
    assert here.returncode == 0, here.stderr
    a = json.loads((tmp_path / "launched" / "metrics.json").read_text())
    b = json.loads((tmp_path / "here" / "metrics.json").read_text())
    assert a.keys() == b.keys()
    assert {k: v for k, v in a.items() if not k.startswith(TIMING)} == {
        k: v for k, v in b.items() if not k.startswith(TIMING)
    }
    with (
        np.load(tmp_path / "launched" / "trace.npz") as ta,
        np.load(tmp_path / "here" / "trace.npz") as tb,
    ):
        for key in ("positions", "velocities", "inputs", "broadcast", "bytes_sent"):
            np.testing.assert_array_equal(ta[key], tb[key])
    # every process exited by itself, and nothing listens on the world's port (SO_REUSEADDR:
    # its closed connections may linger in TIME_WAIT, as TCP's do, but a listener refuses it)
    assert agent_processes(port) == []
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))


def test_a_port_in_use_is_refused_before_any_process_starts(mascot_here, tmp_path):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        proc = mascot_here("launch", "ch6_expC_n5", *SHORT, "--port", str(port), cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"error: --port: 127.0.0.1:{port} is in use"
    assert not any(tmp_path.iterdir())
    assert agent_processes(port) == []


def test_an_agent_id_outside_the_scenario_is_one_line(mascot_here, tmp_path):
    proc = mascot_here(
        "agent", "--id", "5", "--scenario", "ch6_expA_n5", "--connect", "tcp/127.0.0.1:9",
        cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.strip() == "error: --id: must be in [0, 4] for this scenario, got 5"


def test_a_microgrid_has_no_agents_to_launch(mascot_here, tmp_path):
    proc = mascot_here("launch", "ch8_example1_day", "--quiet", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: launch:")
    assert not any(tmp_path.iterdir())


def test_an_unreachable_endpoint_is_one_line(mascot_here, tmp_path):
    port = free_port()  # nobody listens there
    proc = mascot_here(
        "agent", "--id", "1", "--scenario", "ch6_expA_n5", "--connect", f"tcp/127.0.0.1:{port}",
        cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 2
    line = proc.stderr.strip()
    assert "\n" not in line and line.startswith(
        f"error: --connect: cannot reach tcp/127.0.0.1:{port}"
    )


def test_realtime_paces_the_steps_and_keeps_the_numbers(mascot_here, tmp_path):
    """--clock realtime applies each step's commands Ts after the previous one's: the run takes
    at least its simulated time on the wall clock, reports its deadline misses, and computes
    what lockstep computes."""
    import time

    sets = ("--set", "path.laps=0.05", "--set", "swarm.n_agents=3", "--no-plots")
    start = time.monotonic()
    real = mascot_here("launch", "ch6_expC_n5", *sets, "--clock", "realtime", "--out", "rt",
                       cwd=tmp_path)  # fmt: skip
    wall = time.monotonic() - start
    assert real.returncode == 0, real.stderr
    assert "realtime: " in real.stdout and "deadline" in real.stdout
    assert "over Zenoh: " in real.stdout and " agent calls" in real.stdout
    lock = mascot_here("launch", "ch6_expC_n5", *sets, "--quiet", "--out", "ls", cwd=tmp_path)
    assert lock.returncode == 0, lock.stderr
    a = json.loads((tmp_path / "rt" / "metrics.json").read_text())
    b = json.loads((tmp_path / "ls" / "metrics.json").read_text())
    assert wall >= a["mission_time_s"]
    assert {k: v for k, v in a.items() if not k.startswith(TIMING)} == {
        k: v for k, v in b.items() if not k.startswith(TIMING)
    }


def test_an_unknown_clock_is_refused(mascot_here, tmp_path):
    proc = mascot_here("launch", "ch6_expC_n5", "--clock", "fast", "--quiet", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "error: --clock: one of lockstep, realtime, got 'fast'"
    assert not any(tmp_path.iterdir())
