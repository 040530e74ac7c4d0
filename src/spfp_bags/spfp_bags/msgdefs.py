"""A rosbags typestore with ROS 2 Jazzy's standard types and spfp_msgs, registered from the installed
.msg files (the single source of our types)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

SPFP_TYPES = ("PathState", "SyncStatus", "UnicycleCommand")


def msg_dir() -> Path:
    """share/spfp_msgs/msg of the installed spfp_msgs."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("spfp_msgs")) / "msg"


@lru_cache(maxsize=1)
def typestore() -> Typestore:
    """Jazzy's types plus spfp_msgs/msg/*."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for name in SPFP_TYPES:
        types.update(get_types_from_msg((msg_dir() / f"{name}.msg").read_text(), f"spfp_msgs/msg/{name}"))
    store.register(types)
    return store
