"""`./spfp view`: a live web view of the team on http://127.0.0.1:PORT/ (this machine only).

A node (`/spfp_view`) listens to the contract topics, live or from a bag being played, and keeps a
snapshot: the unicycle's pose, the arm's joint origins and wrist (forward kinematics of the URDF it reads
on /manipulator/robot_description), both robots' path coordinates, the active constraint's zero set in the
eta1_a-eta1_b plane (from the configuration the path states carry, so a switch by parameter shows), and
G and e_v over the last minute. The curves come from /unicycle/path and /manipulator/path (transient
local). A stdlib HTTP server in a thread serves the page (view_page.py) and the snapshot as JSON; the
page polls it and draws on canvases (no WebGL, so a headless browser renders it too).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import threading
from collections import deque
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np

HISTORY_S = 60.0  # [s, simulated] of G and e_v kept
HISTORY_DT = 0.02  # [s, simulated] between two history samples
ZERO_GRID = 160


def zero_set(constraint, la: float, lb: float, n: int = ZERO_GRID) -> list[list[float]]:  # noqa: ANN001
    """Points of G(eta1_a, eta1_b) = 0 on [0, L_a) x [0, L_b): the centres of the grid cells where G
    changes sign (a position constraint; a velocity constraint has no zero set in this plane)."""
    if getattr(constraint, "domain", "position") != "position":
        return []
    a = np.linspace(0.0, la, n + 1)
    b = np.linspace(0.0, lb, n + 1)
    g = np.array([[constraint.evaluate(float(x), float(y)).g for y in b] for x in a])
    s = np.sign(g)
    cells = (s[:-1, :-1] != s[1:, :-1]) | (s[:-1, :-1] != s[:-1, 1:])
    i, j = np.nonzero(cells)
    return [[float(0.5 * (a[p] + a[p + 1])), float(0.5 * (b[q] + b[q + 1]))] for p, q in zip(i, j, strict=True)]


class Snapshot:
    """What the page shows, updated by the node's callbacks and read by the HTTP threads."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.scene: dict = {"curve_a": [], "curve_b": [], "la": None, "lb": None, "zero_set": [], "constraint": ""}
        self.state: dict = {
            "t": None, "unicycle": None, "arm": None, "eta": [None, None], "status": None, "scene_rev": 0,
        }  # fmt: skip
        self.history: deque = deque(maxlen=int(HISTORY_S / HISTORY_DT))
        self.updates = 0

    def json(self, what: str) -> bytes:
        with self.lock:
            if what == "scene":
                return json.dumps(self.scene).encode()
            out = dict(self.state, history=list(self.history), updates=self.updates)
            return json.dumps(out).encode()


def make_node(snap: Snapshot):  # noqa: ANN201
    from nav_msgs.msg import Odometry, Path
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from spfp_ros.topics import (
        ARM_JOINTS,
        ARM_PATH,
        LATCHED_QOS,
        ROBOT_DESCRIPTION,
        SYNC_STATUS,
        UNICYCLE_ODOM,
        UNICYCLE_PATH,
    )  # fmt: skip
    from std_msgs.msg import String

    from spfp_core.runs.scenario import default_urdf
    from spfp_core.sync.config import build_constraint
    from spfp_msgs.msg import PathState, SyncStatus
    from spfp_ros import cdr

    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)  # a viewer takes what it gets

    class ViewNode(Node):
        def __init__(self) -> None:
            super().__init__("spfp_view")
            self.arm = None
            self._load_arm(default_urdf().read_text())  # until a robot_description says otherwise (a bag has none)
            self.drawn = None  # what the zero set on the page was computed for
            self.eta: list[float | None] = [None, None]
            self.lengths: list[float | None] = [None, None]  # L_a, L_b as the path states carry them
            self.next_hist, self.last_t = -math.inf, -math.inf
            self.create_subscription(Path, "/unicycle/path", lambda m: self._on_path("curve_a", m), LATCHED_QOS)
            self.create_subscription(Path, "/manipulator/path", lambda m: self._on_path("curve_b", m), LATCHED_QOS)
            self.create_subscription(String, ROBOT_DESCRIPTION, self._on_urdf, LATCHED_QOS)
            self.create_subscription(Odometry, UNICYCLE_ODOM, self._on_odom, qos, raw=True)
            self.create_subscription(JointState, ARM_JOINTS, self._on_joints, qos, raw=True)
            self.create_subscription(PathState, UNICYCLE_PATH, lambda b: self._on_path_state(0, b), qos, raw=True)
            self.create_subscription(PathState, ARM_PATH, lambda b: self._on_path_state(1, b), qos, raw=True)
            self.create_subscription(SyncStatus, SYNC_STATUS, self._on_status, qos)

        def _on_path(self, key: str, msg: Path) -> None:
            pts = [[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in msg.poses]
            with snap.lock:
                snap.scene[key] = pts
                snap.state["scene_rev"] += 1

        def _on_urdf(self, msg: String) -> None:
            self._load_arm(msg.data)

        def _load_arm(self, urdf: str) -> None:
            import pinocchio as pin

            try:
                model = pin.buildModelFromXML(urdf)
            except Exception as err:  # noqa: BLE001 - any parse error: keep the arm we have, say why
                self.get_logger().warning(f"robot_description not usable: {err}")
                return
            if not model.existFrame("wrist"):
                self.get_logger().warning("robot_description has no frame 'wrist': keeping the arm drawn so far")
                return
            self.arm = (model, model.createData(), model.getFrameId("wrist"))

        def _on_odom(self, buf: bytes) -> None:
            try:
                ns, x = cdr.odometry(buf)
            except Exception:  # noqa: BLE001 - a viewer drops what it cannot read
                return
            with snap.lock:
                snap.state["t"] = ns * 1e-9
                snap.state["unicycle"] = [x.x1, x.x2, x.x3, x.x4]
                snap.updates += 1

        def _on_joints(self, buf: bytes) -> None:
            if self.arm is None:
                return
            import pinocchio as pin

            model, data, wrist = self.arm
            try:
                ns, q, _ = cdr.joint_positions(buf, [str(n) for n in model.names[1:]])
            except Exception:  # noqa: BLE001
                return
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            pts = [data.oMi[j].translation.tolist() for j in range(1, model.njoints)]
            pts.append(data.oMf[wrist].translation.tolist())
            with snap.lock:
                snap.state["arm"] = pts
                snap.state["t"] = ns * 1e-9

        def _on_path_state(self, robot: int, buf: bytes) -> None:
            try:
                peer, cfg = cdr.path_state(buf)
            except Exception:  # noqa: BLE001
                return
            self.eta[robot] = peer.eta1
            self.lengths[robot] = peer.path_length
            la, lb = self.lengths
            # only what the zero set depends on, not the config's version, origin or switch time (a grid
            # of ZERO_GRID^2 evaluations is not redone for a change the page would not show)
            drawn = (cfg.name, cfg.kind, tuple(cfg.params), la, lb)
            if drawn != self.drawn and la and lb:
                self.drawn = drawn
                try:
                    zs = zero_set(build_constraint(cfg, la, lb), la, lb)
                except Exception:  # noqa: BLE001 - a config the viewer cannot draw
                    zs = []
                with snap.lock:
                    snap.scene.update(zero_set=zs, constraint=cfg.name, kind=cfg.kind, la=la, lb=lb)
                snap.state["scene_rev"] += 1  # the page fetches the scene again
            with snap.lock:
                snap.state["eta"] = list(self.eta)

        def _on_status(self, msg: SyncStatus) -> None:
            t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            with snap.lock:
                snap.state["status"] = {"g": msg.g, "e_v": msg.e_v, "constraint": msg.constraint, "team": msg.team}
                if t < self.last_t - 1.0:  # time went back (a restarted plant, a bag played again)
                    snap.history.clear()
                    self.next_hist = -math.inf
                if t >= self.next_hist:
                    snap.history.append([t, msg.g, msg.e_v])
                    self.next_hist = t + HISTORY_DT
                self.last_t = t

    return ViewNode()


def curves_of_bag(bag: str) -> dict:
    """The scene's curves from the scenario a bag of ours stores (`launch --record`, `demo`)."""
    from pathlib import Path

    import yaml
    from spfp_bags.bag_read import bag_scenario_text

    from spfp_core.runs.scenario import parse_scenario

    text = bag_scenario_text(Path(bag))
    if text is None:
        raise ValueError("no scenario stored in it (not a bag of ./spfp launch --record or ./spfp demo)")
    ca, cb = parse_scenario(yaml.safe_load(text)).curves()
    pts = [[[*p, 0.0][:3] for p in c.sample(400).tolist()] for c in (ca, cb)]
    return {"curve_a": pts[0], "curve_b": pts[1]}


def make_server(snap: Snapshot, port: int) -> ThreadingHTTPServer:
    from .view_page import PAGE

    class Handler(BaseHTTPRequestHandler):
        def do_GET(self) -> None:  # noqa: N802 - the stdlib's name
            path = self.path.split("?", 1)[0]
            if path in ("/", "/index.html"):
                body, kind = PAGE.encode(), "text/html; charset=utf-8"
            elif path in ("/scene.json", "/state.json"):
                body, kind = snap.json(path[1:-5]), "application/json"
            else:
                self.send_error(404, "not found")
                return
            self.send_response(200)
            self.send_header("Content-Type", kind)
            self.send_header("Cache-Control", "no-store")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args: object) -> None:  # quiet: a page polls ten times a second
            pass

    return ThreadingHTTPServer(("127.0.0.1", port), Handler)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="spfp view", description=__doc__.split("\n\n")[0])
    ap.add_argument("--port", type=int, default=8765, help="port on 127.0.0.1 (0: any free one; default 8765)")
    ap.add_argument("--bag", help="the curves from this bag's stored scenario (a bag being played has no /*/path)")
    args = ap.parse_args(argv)
    if not 0 <= args.port <= 65535:
        print(f"spfp view: --port must be in 0..65535, got {args.port}", file=sys.stderr)
        return 2
    snap = Snapshot()
    if args.bag:
        try:
            snap.scene.update(curves_of_bag(args.bag))
        except Exception as err:  # noqa: BLE001 - any reason the bag's scenario is unusable: say it, exit 2
            print(f"spfp view: --bag {args.bag}: {err}", file=sys.stderr)
            return 2
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from spfp_ros.node_main import stopped_by_signal

    try:
        server = make_server(snap, args.port)
    except OSError as err:
        print(f"spfp view: cannot serve on 127.0.0.1:{args.port}: {err.strerror}", file=sys.stderr)
        return 2
    threading.Thread(target=server.serve_forever, daemon=True).start()
    print(f"spfp view: http://127.0.0.1:{server.server_address[1]}/", flush=True)
    rclpy.init()
    node = make_node(snap)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError as err:
        if not stopped_by_signal(err):
            raise
        # Ctrl-C while a message was being taken (seen in CI, twice): a clean stop all the same
    finally:
        server.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
