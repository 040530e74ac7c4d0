"""Read a rosbag2 folder with our contract topics into a spfp_core.metrics.Trace (rosbags AnyReader:
the message definitions stored in the bag decode our own types)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml
from rosbags.highlevel import AnyReader

from spfp_core.errors import SpfpError
from spfp_core.metrics import Trace

from .bag_write import SCENARIO_KEY
from .topics import quaternion_yaw


class BagError(SpfpError):
    """A bag folder is missing, unreadable or lacks the topics asked for."""


def _secs(ns: int) -> float:
    return ns * 1e-9


def bag_scenario_text(bag: Path) -> str | None:
    """The scenario YAML stored in the bag's metadata (custom_data), if any."""
    meta = bag / "metadata.yaml"
    if not meta.is_file():
        raise BagError(f"{bag}: not a rosbag2 folder (no metadata.yaml)")
    info = yaml.safe_load(meta.read_text()).get("rosbag2_bagfile_information", {})
    return (info.get("custom_data") or {}).get(SCENARIO_KEY)


def read_trace(bag: Path) -> Trace:
    """All signals the metrics and figures need, stamped by their headers."""
    want = (
        "/unicycle/odom",
        "/manipulator/joint_states",
        "/sync/status",
        "/unicycle/path_state",
        "/manipulator/path_state",
        "/unicycle/cmd",
        "/manipulator/cmd",
    )
    rows: dict[str, list] = {k: [] for k in want}
    try:
        with AnyReader([bag]) as reader:
            have = {c.topic for c in reader.connections}
            missing = [t for t in want if t not in have]
            if missing:
                raise BagError(f"{bag}: missing topics {missing}")
            conns = [c for c in reader.connections if c.topic in want]
            for conn, _, raw in reader.messages(connections=conns):
                m = reader.deserialize(raw, conn.msgtype)
                st = m.header.stamp
                t = st.sec + 1e-9 * st.nanosec
                topic = conn.topic
                if topic == "/unicycle/odom":
                    o = m.pose.pose.orientation
                    p = m.pose.pose.position
                    rows[topic].append((t, p.x, p.y, quaternion_yaw(o.x, o.y, o.z, o.w), m.twist.twist.linear.x))
                elif topic == "/manipulator/joint_states":
                    rows[topic].append((t, *m.position))
                elif topic == "/sync/status":
                    rows[topic].append((t, m.g, m.e_v, m.constraint))
                elif topic == "/unicycle/path_state":
                    rows[topic].append((t, m.mode, m.eta1))
                elif topic == "/manipulator/path_state":
                    rows[topic].append((t, m.eta1))
                elif topic == "/unicycle/cmd":
                    rows[topic].append((t, m.u1, m.u2))
                else:
                    rows[topic].append((t, *m.effort))
    except BagError:
        raise
    except Exception as err:  # rosbags raises several types for unreadable bags
        raise BagError(f"{bag}: cannot read the bag: {err}") from None

    def unique(topic: str) -> list:
        """Rows sorted by stamp, one per stamp (the plant republishes a state while it waits for commands)."""
        seen: dict[float, tuple] = {}
        for r in rows[topic]:
            seen.setdefault(r[0], r)
        return [seen[t] for t in sorted(seen)]

    def arr(topic: str) -> np.ndarray:
        a = np.array(unique(topic), dtype=float)
        if a.size == 0:
            raise BagError(f"{bag}: no messages on {topic}")
        return a

    odom, js = arr("/unicycle/odom"), arr("/manipulator/joint_states")
    status = unique("/sync/status")
    mode, ca, cb = arr("/unicycle/path_state"), arr("/unicycle/cmd"), arr("/manipulator/cmd")
    psb = arr("/manipulator/path_state")
    common, ia, ib = np.intersect1d(mode[:, 0], psb[:, 0], return_indices=True)
    trace = Trace(
        odom[:, 0],
        odom[:, 1:],
        js[:, 0],
        js[:, 1:5],
        np.array([r[0] for r in status]),
        np.array([r[1] for r in status]),
        np.array([r[2] for r in status]),
        [r[3] for r in status],
        mode[:, 0],
        mode[:, 1].astype(int),
        ca[:, 0],
        ca[:, 1:],
        cb[:, 0],
        cb[:, 1:5],
    )
    trace.extra["eta"] = (common, mode[ia, 2], psb[ib, 1])
    return trace
