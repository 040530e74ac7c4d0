"""For RViz: each controller publishes its path as nav_msgs/Path (transient local, once, so a late RViz
still gets it) and visualization_msgs markers of its robot at `marker_rate` (simulated time).

Topics: /unicycle/path and /unicycle/markers (frame odom: the unicycle as an arrow at its pose, the foot
of its projection sigma_a(eta1) as a sphere, the line between them), /manipulator/path and
/manipulator/markers (frame manipulator/base_link: the wrist, its foot on C_b, the line between them).
The markers are off the control loop's critical path: built from the observation of the step, published
after its command, and only every 1 / marker_rate seconds of simulated time.
"""

from __future__ import annotations

from collections.abc import Callable

from geometry_msgs.msg import Point, PoseStamped, Quaternion
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from spfp_core.geometry.curve import ClosedCurve

from .convert import to_stamp, yaw_to_quaternion
from .topics import LATCHED_QOS

PATH_POINTS = 400
MARKER_QOS_DEPTH = 10
ROBOT = ColorRGBA(r=0.1, g=0.4, b=0.9, a=1.0)
FOOT = ColorRGBA(r=0.9, g=0.2, b=0.1, a=1.0)


def path_message(
    curve: ClosedCurve, frame: str, stamp_ns: int = 0, n: int = PATH_POINTS,
    moved: Callable[[list[float]], list[float]] | None = None,
) -> Path:  # fmt: skip
    """The closed curve as a Path of n + 1 poses (first = last), each oriented along the tangent in 2-D;
    `moved`: a 3-D curve's points into `frame` (None: they are in it)."""
    import math

    msg = Path()
    msg.header.frame_id = frame
    msg.header.stamp = to_stamp(stamp_ns)
    for k in range(n + 1):
        jet = curve.jet((curve.length * k / n) % curve.length)
        ps = PoseStamped()
        ps.header = msg.header
        p = jet[0]
        if moved is not None and len(p) > 2:
            p = moved(list(p))
        ps.pose.position = Point(x=p[0], y=p[1], z=p[2] if len(p) > 2 else 0.0)
        yaw = math.atan2(jet[1][1], jet[1][0])
        ps.pose.orientation = _quat(yaw) if len(p) == 2 else Quaternion(w=1.0)
        msg.poses.append(ps)
    return msg


def _quat(yaw: float) -> Quaternion:
    x, y, z, w = yaw_to_quaternion(yaw)
    return Quaternion(x=x, y=y, z=z, w=w)


def _point(p: list[float]) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]) if len(p) > 2 else 0.0)


def robot_markers(
    frame: str, stamp_ns: int, ns: str, position: list[float], foot: list[float], yaw: float | None
) -> MarkerArray:
    """The robot (an arrow at its pose in 2-D, a sphere in 3-D), its foot on the path, the line between."""
    stamp = to_stamp(stamp_ns)
    body = Marker(ns=ns, id=0, action=Marker.ADD, color=ROBOT)
    body.header.frame_id, body.header.stamp = frame, stamp
    body.pose.position = _point(position)
    if yaw is not None:
        body.type = Marker.ARROW
        body.pose.orientation = _quat(yaw)
        body.scale.x, body.scale.y, body.scale.z = 0.04, 0.008, 0.008
    else:
        body.type = Marker.SPHERE
        body.pose.orientation.w = 1.0
        body.scale.x = body.scale.y = body.scale.z = 0.015
    dot = Marker(ns=ns, id=1, type=Marker.SPHERE, action=Marker.ADD, color=FOOT)
    dot.header = body.header
    dot.pose.position = _point(foot)
    dot.pose.orientation.w = 1.0
    dot.scale.x = dot.scale.y = dot.scale.z = 0.006
    line = Marker(ns=ns, id=2, type=Marker.LINE_STRIP, action=Marker.ADD, color=FOOT)
    line.header = body.header
    line.pose.orientation.w = 1.0
    line.scale.x = 0.001
    line.points = [_point(position), _point(foot)]
    return MarkerArray(markers=[body, dot, line])


class RvizPublisher:
    """Owned by a controller node: the Path once, the markers at most every `period_ns` of simulated time."""

    def __init__(
        self, node, prefix: str, frame: str, curve: ClosedCurve, rate_hz: float,  # noqa: ANN001
        moved: Callable[[list[float]], list[float]] | None = None,
    ) -> None:  # fmt: skip
        """`moved`: the curve's and the robot's 3-D points into `frame` (None: they are in it)."""
        self.frame, self.curve, self.moved = frame, curve, moved
        self.ns = prefix.strip("/")
        self.path_pub = node.create_publisher(Path, f"{prefix}/path", LATCHED_QOS)
        self.path_pub.publish(path_message(curve, frame, moved=moved))
        self.marker_pub = node.create_publisher(MarkerArray, f"{prefix}/markers", MARKER_QOS_DEPTH) if rate_hz else None
        self.period_ns = int(1e9 / rate_hz) if rate_hz else 0
        self._next_ns = 0

    def due(self, stamp_ns: int) -> bool:
        if stamp_ns < self._next_ns - self.period_ns:  # time went back (a restarted plant): start over
            self._next_ns = 0
        if self.marker_pub is None or stamp_ns < self._next_ns:
            return False
        self._next_ns = stamp_ns + self.period_ns
        return True

    def publish(self, stamp_ns: int, position: list[float], eta1: float, yaw: float | None) -> None:
        foot = self.curve.point(eta1 % self.curve.length)
        if self.moved is not None and len(foot) > 2:
            foot, position = self.moved(foot), self.moved(list(position))
        self.marker_pub.publish(robot_markers(self.frame, stamp_ns, self.ns, position, foot, yaw))
