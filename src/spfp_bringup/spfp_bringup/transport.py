"""Which DDS transports the processes of a launch use (`./spfp launch --transport`).

`udp` (the default): UDP on the loopback interface only, no shared memory
(share/spfp_bringup/config/fastdds_localhost_udp.xml): a stopped (SIGSTOP, a debugger) or killed process
cannot block the publishers that write to it. `shm`: what the environment gives (with `./spfp`'s
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, rmw_fastrtps uses Fast DDS's shared memory and UDP on the loopback
interface), a few percent faster, but a stopped or killed process can block its peers inside publish() for
seconds (docs/status.md)."""

from __future__ import annotations

from pathlib import Path

TRANSPORTS = ("udp", "shm")
DEFAULT_TRANSPORT = "udp"
PROFILE = "fastdds_localhost_udp.xml"
PROFILE_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")  # Fast DDS 2.x, 3


def profile_path() -> Path:
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("spfp_bringup")) / "config" / PROFILE


def transport_env(transport: str, env: dict[str, str]) -> dict[str, str]:
    """`env` for processes on `transport`. The UDP profile takes effect only outside rmw_fastrtps' localhost
    range (which sets the transports itself, shared memory included): the range becomes SUBNET, and the
    profile's locators keep discovery and data on 127.0.0.1 all the same."""
    if transport not in TRANSPORTS:
        raise ValueError(f"transport {transport!r}: not one of {', '.join(TRANSPORTS)}")
    if transport == "shm":
        return dict(env)
    rmw = env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    if rmw != "rmw_fastrtps_cpp":
        raise ValueError(f"transport 'udp' is a Fast DDS profile: RMW_IMPLEMENTATION is {rmw}")
    for var in PROFILE_VARS:
        if env.get(var):  # a profile of the user's own would be replaced without a word
            raise ValueError(f"transport 'udp' sets {var}, which is already {env[var]}: unset it, or keep the default")
    try:
        path = profile_path()
    except KeyError:  # ament_index's PackageNotFoundError
        raise ValueError("transport 'udp': spfp_bringup not found (source install/setup.bash)") from None
    if not path.is_file():
        raise ValueError(f"transport 'udp': {path} is not installed (colcon build spfp_bringup)")
    out = {**env, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", **dict.fromkeys(PROFILE_VARS, str(path))}
    out.pop("ROS_LOCALHOST_ONLY", None)  # rcl still honours the deprecated variable: LOCALHOST, shared memory
    return out
