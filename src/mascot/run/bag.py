"""A swarm run recorded as a ROS 2 bag (`mascot run ... --bag PATH`, the extra `mascot[ros]`):
a rosbag2 folder in MCAP storage with standard message types, written with the `rosbags`
library, so the run opens in Foxglove or replays with `ros2 bag play PATH`.

Topics (drone i = agent i, 0 the leader; stamps in simulated time from 0):

- `/mascot/drone<i>/pose`, `geometry_msgs/msg/PoseStamped`, every sample k = 0..T: the
  position (frame "world", z up); the orientation is identity (the swarms' traces keep no
  attitude);
- `/mascot/drone<i>/cmd`, every step k = 0..T-1: the command applied over [t_k, t_k+1), a
  `geometry_msgs/msg/Twist` (linear velocity, m/s) or, for a swarm commanding accelerations
  (ch. 7, `INPUT_KIND = "acceleration"`), a `geometry_msgs/msg/Accel` (m/s^2);
- `/mascot/reference`, `nav_msgs/msg/Path`, once at t = 0: the leader's reference over the
  run, when the result has one.

PATH is the bag's folder (its storage file PATH/<name>.mcap, rosbags' layout). It is written
beside PATH and renamed to it when complete: a failed write leaves nothing at PATH, and an
existing PATH is never touched.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np

from mascot.errors import ConfigError

__all__ = ["EXTRA_HINT", "check_bag", "write_bag"]

EXTRA_HINT = "rosbags is not installed: pip install 'mascot[ros]'"
FRAME = "world"


def _rosbags():
    try:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:
        raise ImportError(EXTRA_HINT) from exc
    return Writer, StoragePlugin, get_typestore(Stores.ROS2_HUMBLE)


def check_bag(path: Path, result_type: type) -> None:
    """ConfigError naming --bag unless a bag of this kind of run can be written at `path`."""
    if "positions" not in getattr(result_type, "__dataclass_fields__", {}):
        raise ConfigError("--bag: records a swarm's drones; this run has none")
    try:
        _rosbags()
    except ImportError as exc:
        raise ConfigError(f"--bag: {exc}") from None
    if path.exists():
        raise ConfigError(f"--bag: {path} exists (mascot writes a new bag, never over a path)")
    if not path.parent.is_dir():
        raise ConfigError(f"--bag: the folder {path.parent} does not exist")


def _stamp(ts, t: float):
    ns = int(round(t * 1e9))
    return ts.types["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)


def _pose(ts, t: float, p: np.ndarray):
    m = ts.types
    point = m["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=float(p[2]))
    q = m["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    header = m["std_msgs/msg/Header"](stamp=_stamp(ts, t), frame_id=FRAME)
    return m["geometry_msgs/msg/PoseStamped"](
        header=header, pose=m["geometry_msgs/msg/Pose"](position=point, orientation=q)
    )


def _vector(ts, v: np.ndarray):
    return ts.types["geometry_msgs/msg/Vector3"](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def write_bag(path: Path, result) -> None:
    """Write `result` (a swarm's trace: time, positions, inputs) as the bag at `path`."""
    writer_cls, storage, ts = _rosbags()
    time, positions, inputs = result.time, result.positions, result.inputs
    acceleration = getattr(result, "INPUT_KIND", "velocity") == "acceleration"
    cmd_type = "geometry_msgs/msg/Accel" if acceleration else "geometry_msgs/msg/Twist"
    zero = np.zeros(3)
    # Written under a hidden sibling folder, as PATH's own name (rosbags names the storage
    # file after its folder: PATH/<name>.mcap), then moved to PATH.
    staging = path.with_name(f".{path.name}.partial-{os.getpid()}")
    staging.mkdir()
    tmp = staging / path.name
    try:
        with writer_cls(tmp, version=9, storage_plugin=storage.MCAP) as bag:
            poses = [
                bag.add_connection(f"/mascot/drone{i}/pose", "geometry_msgs/msg/PoseStamped",
                                   typestore=ts)
                for i in range(positions.shape[1])
            ]  # fmt: skip
            cmds = [
                bag.add_connection(f"/mascot/drone{i}/cmd", cmd_type, typestore=ts)
                for i in range(positions.shape[1])
            ]
            reference = _reference(result)
            if reference is not None:
                ref = bag.add_connection("/mascot/reference", "nav_msgs/msg/Path", typestore=ts)
                header = ts.types["std_msgs/msg/Header"](stamp=_stamp(ts, 0.0), frame_id=FRAME)
                path_msg = ts.types["nav_msgs/msg/Path"](
                    header=header,
                    poses=[_pose(ts, t, p) for t, p in zip(time, reference, strict=True)],
                )
                bag.write(ref, 0, ts.serialize_cdr(path_msg, "nav_msgs/msg/Path"))
            for k, t in enumerate(time):
                ns = int(round(t * 1e9))
                for i, conn in enumerate(poses):
                    msg = _pose(ts, t, positions[k, i])
                    bag.write(conn, ns, ts.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped"))
                if k == len(inputs):
                    continue
                for i, conn in enumerate(cmds):
                    # Twist and Accel alike: a linear and an angular Vector3
                    msg = ts.types[cmd_type](linear=_vector(ts, inputs[k, i]),
                                             angular=_vector(ts, zero))  # fmt: skip
                    bag.write(conn, ns, ts.serialize_cdr(msg, cmd_type))
        tmp.rename(path)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _reference(result) -> np.ndarray | None:
    """(T+1, 3) m, the leader's reference at each sample, if the result has one."""
    ref = getattr(result, "reference", None)  # ch. 6: p-bar(t), 3-D
    if ref is None:
        ref2 = getattr(result, "path_ref", None)  # ch. 4/5/7: the point on the path, 2-D
        if ref2 is None:
            return None
        ref = np.column_stack([ref2, np.zeros(len(ref2))])
    return np.asarray(ref, dtype=float)
