"""`./spfp bag info DIR`: what `ros2 bag info` prints, from a rosbag2 folder's metadata.yaml."""

from __future__ import annotations

import time
from pathlib import Path

import yaml

from .bag_read import BagError, bag_recording, completeness_line


def _size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024.0
    return f"{n:.1f} GiB"


def _when(ns: int) -> str:
    sec, rem = divmod(ns, 1_000_000_000)
    return time.strftime("%b %e %Y %H:%M:%S", time.gmtime(sec)) + f".{rem:09d} ({sec}.{rem:09d})"


def bag_info(bag: Path) -> str:
    """The report of `ros2 bag info` for the bag folder `bag`; BagError if it is not one."""
    meta = bag / "metadata.yaml"
    if not bag.is_dir():
        raise BagError(f"{bag}: no such bag folder")
    if not meta.is_file():
        raise BagError(f"{bag}: not a rosbag2 folder (no metadata.yaml)")
    try:
        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
    except (yaml.YAMLError, KeyError, TypeError) as err:
        raise BagError(f"{meta}: not a rosbag2 metadata file ({err})") from None
    files = [f["path"] for f in info.get("files", [])] or info.get("relative_file_paths", [])
    size = sum((bag / f).stat().st_size for f in files if (bag / f).is_file())
    start = int(info["starting_time"]["nanoseconds_since_epoch"])
    dur = int(info["duration"]["nanoseconds"])
    topics = info.get("topics_with_message_count", [])
    lines = [
        f"Files:             {files[0] if files else ''}",
        *(f"                   {f}" for f in files[1:]),
        f"Bag size:          {_size(size)}",
        f"Storage id:        {info.get('storage_identifier', '')}",
        f"ROS Distro:        {info.get('ros_distro', '') or 'unknown'}",
        f"Duration:          {dur // 1_000_000_000}.{dur % 1_000_000_000:09d}s",
        f"Start:             {_when(start)}",
        f"End:               {_when(start + dur)}",
        f"Messages:          {info.get('message_count', 0)}",
    ]
    for i, t in enumerate(topics):
        meta_t = t["topic_metadata"]
        head = "Topic information: " if i == 0 else "                   "
        lines.append(
            f"{head}Topic: {meta_t['name']} | Type: {meta_t['type']} | Count: {t['message_count']} | "
            f"Serialization Format: {meta_t.get('serialization_format', 'cdr')}"
        )
    rec = bag_recording(bag)
    if rec is not None:  # what our recorder counted (not in ros2 bag info's report)
        lines.append(f"Recording:         {completeness_line(rec)}")
    lines += ["Service:           0", "Service information: "]
    return "\n".join(lines)
