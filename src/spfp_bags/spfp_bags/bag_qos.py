"""QoS between rclpy and rosbag2's metadata (offered_qos_profiles), and the QoS a recorder or a player
uses for a topic, adapted to its publishers as rosbag2 does."""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

# A player without recorded QoS, and a recorder of a topic whose publishers it does not know yet, use
# the contract topics' own QoS (spfp_ros.topics.STREAM_QOS): reliable and deep enough for 1 s at 1 kHz.
DEFAULT_DEPTH = 1000


def _time(d: Duration) -> QosTime:
    sec, nsec = divmod(d.nanoseconds, 1_000_000_000)
    return QosTime(sec, nsec)


def _duration(t: QosTime) -> Duration:
    return Duration(nanoseconds=t.sec * 1_000_000_000 + t.nsec)


def to_bag(q: QoSProfile) -> Qos:
    """An rclpy profile as rosbags stores it in metadata.yaml (the enums share rmw's values)."""
    return Qos(
        QosHistory(int(q.history)),
        int(q.depth),
        QosReliability(int(q.reliability)),
        QosDurability(int(q.durability)),
        _time(q.deadline),
        _time(q.lifespan),
        QosLiveliness(int(q.liveliness)),
        _time(q.liveliness_lease_duration),
        bool(q.avoid_ros_namespace_conventions),
    )


def from_bag(q: Qos) -> QoSProfile:
    """A recorded profile as an rclpy one (unknown or system-default values fall back to rclpy's)."""
    p = QoSProfile(depth=max(1, int(q.depth)) if q.depth else DEFAULT_DEPTH)
    if q.history in (QosHistory.KEEP_LAST, QosHistory.KEEP_ALL):
        p.history = HistoryPolicy(q.history.value)
    if q.reliability in (QosReliability.RELIABLE, QosReliability.BEST_EFFORT):
        p.reliability = ReliabilityPolicy(q.reliability.value)
    if q.durability in (QosDurability.TRANSIENT_LOCAL, QosDurability.VOLATILE):
        p.durability = DurabilityPolicy(q.durability.value)
    if q.liveliness in (QosLiveliness.AUTOMATIC, QosLiveliness.MANUAL_BY_TOPIC):
        p.liveliness = LivelinessPolicy(q.liveliness.value)
    for name in ("deadline", "lifespan", "liveliness_lease_duration"):
        t = getattr(q, name)
        if 0 < t.sec < 2**31:  # rmw's "infinite" is stored as ~9.2e9 s: keep rclpy's default then
            setattr(p, name, _duration(t))
    return p


def adapted(offered: list[QoSProfile]) -> QoSProfile:
    """The profile that matches every publisher offering `offered` without losing what they send:
    reliable if all of them are, transient local if all of them are, keep all (as rosbag2's recorder)."""
    p = QoSProfile(depth=DEFAULT_DEPTH, history=HistoryPolicy.KEEP_ALL)
    reliable = bool(offered) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = bool(offered) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    p.reliability = ReliabilityPolicy.RELIABLE if reliable or not offered else ReliabilityPolicy.BEST_EFFORT
    p.durability = DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE
    return p


def for_playback(recorded: list[Qos]) -> QoSProfile:
    """The profile a player publishes a topic with: the recorded one (the first publisher's, made
    reliable/transient local only if every recorded publisher was), or the contract QoS."""
    if not recorded:
        return QoSProfile(depth=DEFAULT_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
    profiles = [from_bag(q) for q in recorded]
    p = profiles[0]
    if any(q.reliability == ReliabilityPolicy.BEST_EFFORT for q in profiles):
        p.reliability = ReliabilityPolicy.BEST_EFFORT
    if any(q.durability == DurabilityPolicy.VOLATILE for q in profiles):
        p.durability = DurabilityPolicy.VOLATILE
    return p
