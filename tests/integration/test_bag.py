"""`mascot run --bag`: a run recorded as a ROS 2 bag (rosbag2, MCAP), read back with rosbags'
own reader and CDR deserialiser and checked against the run's trace.npz."""

import importlib.util

import numpy as np
import pytest

needs_rosbags = pytest.mark.skipif(
    importlib.util.find_spec("rosbags") is None, reason="needs the extra mascot[ros]"
)


def read_bag(path):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    out: dict[str, list] = {}
    with Reader(path) as reader:
        for conn, stamp, raw in reader.messages():
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            out.setdefault(conn.topic, []).append((conn.msgtype, stamp, msg))
    return out


@needs_rosbags
@pytest.mark.parametrize(
    ("scenario", "sets", "cmd_type"),
    [
        ("ch6_expC_n5", ["path.laps=0.1"], "geometry_msgs/msg/Twist"),
        ("ch7_grid_n9", ["simulation.max_time_s=5"], "geometry_msgs/msg/Accel"),
    ],
)
def test_the_bag_holds_every_pose_and_command_of_the_trace(
    mascot_here, tmp_path, scenario, sets, cmd_type
):
    from mascot.run.pipeline import read_run

    args = [a for s in sets for a in ("--set", s)]
    proc = mascot_here(
        "run", scenario, *args, "--out", "run", "--bag", "run.mcap", "--quiet", cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    _, trace = read_run(tmp_path / "run")
    bag = read_bag(tmp_path / "run.mcap")
    n = trace.positions.shape[1]
    assert set(bag) == {
        *(f"/mascot/drone{i}/pose" for i in range(n)),
        *(f"/mascot/drone{i}/cmd" for i in range(n)),
        "/mascot/reference",
    }
    stamps = np.round(trace.time * 1e9).astype(np.int64)
    for i in range(n):
        poses = bag[f"/mascot/drone{i}/pose"]
        assert [s for _, s, _ in poses] == stamps.tolist()
        got = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                        for _, _, m in poses])  # fmt: skip
        np.testing.assert_array_equal(got, trace.positions[:, i])
        cmds = bag[f"/mascot/drone{i}/cmd"]
        assert {t for t, _, _ in cmds} == {cmd_type}
        u = np.array([[m.linear.x, m.linear.y, m.linear.z] for _, _, m in cmds])
        np.testing.assert_array_equal(u, trace.inputs[:, i])
        assert [s for _, s, _ in cmds] == stamps[:-1].tolist()
    (path,) = bag["/mascot/reference"]
    assert len(path[2].poses) == len(trace.time)


@needs_rosbags
def test_a_bag_path_that_exists_is_refused_before_the_run(mascot_here, tmp_path):
    (tmp_path / "run.mcap").mkdir()
    (tmp_path / "run.mcap" / "mine.txt").write_text("not mascot's")
    proc = mascot_here(
        "run", "ch6_expC_n5", "--set", "path.laps=0.1", "--out", "run", "--bag", "run.mcap",
        "--quiet", cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: --bag:") and "exists" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]
    assert (tmp_path / "run.mcap" / "mine.txt").read_text() == "not mascot's"


def test_a_run_without_drones_has_no_bag(mascot_here, tmp_path):
    proc = mascot_here(
        "run", "ch8_example1_day", "--out", "run", "--bag", "b", "--quiet", cwd=tmp_path
    )
    assert proc.returncode == 2
    assert "--bag" in proc.stderr
    assert not any(tmp_path.iterdir())
