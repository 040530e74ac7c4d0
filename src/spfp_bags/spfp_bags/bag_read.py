"""Read a rosbag2 folder with our contract topics into a spfp_core.runs.metrics.Trace. MCAP bags as spfp's,
rosbags' and rosbag2's writers leave them (indexed chunks, uncompressed or compressed with zstd or lz4) are
read a column at a time (mcap_scan, cdr_columns); any other bag (SQLite, file or message compression, cut)
message by message with rosbags' AnyReader. Both give the same Trace (tests/test_bag_read.py)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml
from rosbags.highlevel import AnyReader

from spfp_core.errors import SpfpError
from spfp_core.runs.metrics import Trace

from .bag_write import SCENARIO_KEY
from .cdr_columns import ColumnError, ColumnReader
from .mcap_scan import McapScanError, scan
from .topics import quaternion_yaw

RECORDING_KEY = "spfp.recording"  # custom_data: the recorder's completeness (JSON)
SCENARIO_TOPIC = "/spfp/scenario"  # spfp_ros.topics.SCENARIO (this module imports no rclpy)

WANT = (
    "/unicycle/odom",
    "/manipulator/joint_states",
    "/sync/status",
    "/unicycle/path_state",
    "/manipulator/path_state",
    "/unicycle/cmd",
    "/manipulator/cmd",
)

# per topic: header stamps t [s] (sec + 1e-9 nanosec) and the values the Trace needs, a row a message, in
# the order read; /sync/status also the active constraint's name of each row
Columns = dict[str, tuple[np.ndarray, np.ndarray]]


class BagError(SpfpError):
    """A bag folder is missing, unreadable or lacks the topics asked for."""


def bag_folder(path: Path) -> Path:
    """The bag folder of `path`: the folder itself, or for a data file (`x.mcap`, `x.db3`) as `ros2 bag`
    takes it, the folder whose metadata.yaml lists that file."""
    if not path.is_file():
        return path
    meta = path.parent / "metadata.yaml"
    if meta.is_file():
        info = yaml.safe_load(meta.read_text()).get("rosbag2_bagfile_information", {})
        if path.name in (info.get("relative_file_paths") or []):
            return path.parent
    raise BagError(
        f"{path}: a data file outside a bag folder (no metadata.yaml beside it lists it): put it in a folder "
        "of its own and run ./spfp bag reindex FOLDER, which writes the metadata"
    )


def _metadata(bag: Path) -> dict:
    meta = bag / "metadata.yaml"
    if not meta.is_file():
        raise BagError(f"{bag}: not a rosbag2 folder (no metadata.yaml)")
    return yaml.safe_load(meta.read_text()).get("rosbag2_bagfile_information", {})


def bag_scenario_text(bag: Path) -> str | None:
    """The scenario YAML of the run: the bag's metadata (custom_data, what our recorders write) or else the
    first message of the controllers' latched /spfp/scenario topic (what any recorder stores); None if
    the bag holds neither."""
    text = (_metadata(bag).get("custom_data") or {}).get(SCENARIO_KEY)
    if text is not None:
        return text
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == SCENARIO_TOPIC and c.msgtype == "std_msgs/msg/String"]
        for conn, _, raw in reader.messages(connections=conns) if conns else ():  # (none given: rosbags reads all)
            return reader.deserialize(raw, conn.msgtype).data
    return None


def bag_recording(bag: Path) -> dict | None:
    """What the bag's recorder said of it (custom_data spfp.recording, bag_record's completeness): None
    for a bag of another recorder (or of an embedded run, complete by construction)."""
    text = (_metadata(bag).get("custom_data") or {}).get(RECORDING_KEY)
    if text is None:
        return None
    try:
        rec = json.loads(text)
    except ValueError:
        return None
    return rec if isinstance(rec, dict) else None


PLANT_STATE_SUFFIXES = ("/odom", "/joint_states")  # the streams the plant sends at every step, whatever the mode


def completeness_line(rec: dict) -> str:
    """What a recording's completeness (BagRecorder.completeness) says, in a line. A step missing from a
    plant's state stream was lost, and so was one missing from any stream of a lockstep run (every step is
    answered); in realtime a controller answers only the states it receives in time, so the steps missing
    from the controllers' streams were lost or never sent."""
    if rec.get("complete") is None:
        return "missing steps not counted (no control period known: no /spfp/scenario recorded)"
    if rec["complete"]:
        return "every step of every stream recorded (no gap)"
    missing = rec["missing_steps"]
    if rec.get("lockstep"):
        lost, unsure = missing, {}
    else:
        lost = {t: n for t, n in missing.items() if t.endswith(PLANT_STATE_SUFFIXES)}
        unsure = {t: n for t, n in missing.items() if t not in lost}
    parts = []
    if lost:
        each = ", ".join(f"{topic} {n}" for topic, n in lost.items())
        parts.append(f"LOST {sum(lost.values())} messages (steps missing per topic: {each})")
    if unsure:
        each = ", ".join(f"{topic} {n}" for topic, n in unsure.items())
        parts.append(
            f"steps missing from the controllers' streams: {each} (lost, or never sent: "
            "a realtime controller does not answer a state it receives too late)"
        )
    return "; ".join(parts)


def read_trace(bag: Path, columns: bool = True) -> Trace:
    """All signals the metrics and figures need, stamped by their headers; `columns=False` reads message
    by message even where columns would do."""
    try:
        cols, names = _read_columns(bag) if columns else _read_messages(bag)
    except (McapScanError, ColumnError):
        cols, names = _read_messages(bag)
    return _trace(bag, cols, names)


def single_mcap_file(bag: Path) -> Path:
    """The data file of a bag of one MCAP file without file or message compression (what the column
    readers take); McapScanError for any other bag."""
    info = _metadata(bag)
    files = info.get("relative_file_paths") or []
    if info.get("storage_identifier") != "mcap" or info.get("compression_mode") or len(files) != 1:
        raise McapScanError(f"{bag}: not a single MCAP file without file or message compression")
    return bag / files[0]


def _read_columns(bag: Path) -> tuple[Columns, list[str]]:
    buf, located = scan(single_mcap_file(bag), set(WANT))
    missing = [t for t in WANT if t not in located]
    if missing:
        raise BagError(f"{bag}: missing topics {missing}")
    cols: Columns = {}
    names: list[str] = []
    for topic in WANT:
        loc = located[topic]
        r = ColumnReader(buf, loc.start, loc.length, f"{bag}: {topic}")
        sec, nsec = r.stamp()
        t = sec.astype(float) + 1e-9 * nsec.astype(float)
        r.skip_string()  # header.frame_id
        if topic == "/unicycle/odom":
            r.skip_string()  # child_frame_id
            pose = r.f64s(7)
            r.skip_f64s(36)
            v = r.f64s(6)[:, 0]
            yaw = [quaternion_yaw(*q) for q in pose[:, 3:7].tolist()]
            vals = np.column_stack((pose[:, 0], pose[:, 1], yaw, v))
        elif topic in ("/manipulator/joint_states", "/manipulator/cmd"):
            r.skip_strings()  # name
            position = r.f64_seq()
            if topic == "/manipulator/joint_states":
                vals = position
            else:
                r.f64_seq()  # velocity
                vals = r.f64_seq()  # effort
        elif topic == "/sync/status":
            names = r.strings()
            r.skip_string()  # kind
            v = r.f64s(6)
            vals = v[:, [0, 3]]  # g, e_v
        elif topic == "/unicycle/path_state":
            eta1 = r.f64s(3)[:, 0]
            r.f64_seq()  # xi
            r.skip_f64s(1)  # distance
            vals = np.column_stack((r.u8().astype(float), eta1))
        elif topic == "/manipulator/path_state":
            vals = r.f64s(3)[:, :1]
        else:  # /unicycle/cmd
            vals = r.f64s(2)
        cols[topic] = (t, vals)
    return cols, names


def _read_messages(bag: Path) -> tuple[Columns, list[str]]:
    rows: dict[str, list] = {k: [] for k in WANT}
    names: list[str] = []
    try:
        with AnyReader([bag]) as reader:
            have = {c.topic for c in reader.connections}
            missing = [t for t in WANT if t not in have]
            if missing:
                raise BagError(f"{bag}: missing topics {missing}")
            conns = [c for c in reader.connections if c.topic in WANT]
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
                    rows[topic].append((t, m.g, m.e_v))
                    names.append(m.constraint)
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
    cols: Columns = {}
    for topic, r in rows.items():
        a = np.array(r, dtype=float)
        cols[topic] = (a[:, 0], a[:, 1:]) if a.size else (np.zeros(0), np.zeros((0, 0)))
    return cols, names


def _trace(bag: Path, cols: Columns, names: list[str]) -> Trace:
    def unique(topic: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sorted by stamp, one row per stamp (the first read: the plant republishes a state while it
        waits for commands); also the rows' indices."""
        t, vals = cols[topic]
        if len(t) == 0:
            raise BagError(f"{bag}: no messages on {topic}")
        ts, first = np.unique(t, return_index=True)
        return ts, vals[first], first

    odom_t, odom, _ = unique("/unicycle/odom")
    js_t, js, _ = unique("/manipulator/joint_states")
    st_t, st, st_rows = unique("/sync/status")
    mode_t, mode, _ = unique("/unicycle/path_state")
    ca_t, ca, _ = unique("/unicycle/cmd")
    cb_t, cb, _ = unique("/manipulator/cmd")
    psb_t, psb, _ = unique("/manipulator/path_state")
    common, ia, ib = np.intersect1d(mode_t, psb_t, return_indices=True)
    trace = Trace(
        odom_t, odom, js_t, js[:, 0:4], st_t, st[:, 0], st[:, 1], [names[i] for i in st_rows],
        mode_t, mode[:, 0].astype(int), ca_t, ca, cb_t, cb[:, 0:4],
    )  # fmt: skip
    trace.extra["eta"] = (common, mode[ia, 1], psb[ib, 0])
    return trace
