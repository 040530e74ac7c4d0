"""Messages <-> library values for what the nodes publish; incoming messages are decoded and checked by
spfp_ros.cdr (a NaN, an infinity or a wrong size raises MalformedMessageError: the node drops and counts
the message, so nothing non-finite reaches a controller)."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time

from spfp_core.sync.config import SyncConfig
from spfp_msgs.msg import PathState


class MalformedMessageError(ValueError):
    """An incoming message with a non-finite or missing value."""


def stamp_ns(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def to_stamp(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def yaw_to_quaternion(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def fill_config(msg: PathState, cfg: SyncConfig) -> None:
    msg.constraint = cfg.name
    msg.constraint_kind = cfg.kind
    msg.constraint_params = [float(x) for x in cfg.params]
    msg.profile = [float(x) for x in cfg.profile]
    msg.config_version = cfg.version
    msg.config_origin = cfg.origin
    msg.config_effective_ns = cfg.effective_ns
