"""A team's constraint parameters over DDS, a process per member (team4, lockstep): rejected values change
nothing on any member's controller, each refused with a reason that names what was wrong; a switch set on
a member that is not on the edge is taken by every member at the same control step."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest
import test_distributed as td
import yaml
from clock_wait import clock_now, wait_for_clock
from rosbags.highlevel import AnyReader
from spfp_bags.msgdefs import typestore

from spfp_core.runs.scenario import SCENARIOS
from spfp_ros import cdr

pytestmark = pytest.mark.ros

CONTROLLERS = ["/base1_controller", "/base2_controller", "/arm1_controller", "/arm2_controller"]
NAMES = [
    "edges.base1_arm1.constraint", "edges.bases.constraint", "edges.base2_arm2.constraint",
    "edges.base1_arm1.constraints.circle.radius",
]  # fmt: skip


def _unscheduled(tmp_path: Path) -> Path:
    """team4 without its switch at 25 s (the run is stopped by Ctrl-C; a fast host would reach it)."""
    data = yaml.safe_load((SCENARIOS / "team4.yaml").read_text())
    data["schedule"] = [s for s in data["schedule"] if s["time"] == 0.0]
    path = tmp_path / "team4_unscheduled.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _switches(bag: Path, part: str) -> tuple[set[int], dict[str, int]]:
    """The steps from which the configs naming `part` that the members' path states carried take effect,
    and the first step at which each status stream (the arms', the edges') reports a constraint naming it."""
    effective: set[int] = set()
    first: dict[str, int] = {}
    with AnyReader([bag], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if c.topic.endswith(("/path_state", "status"))]
        for c, _, raw in reader.messages(connections=conns):
            if c.topic.endswith("/path_state"):
                _, cfg = cdr.path_state(bytes(raw))
                if part in cfg.name.split(","):
                    effective.add(math.ceil(cfg.effective_ns * 1e-6 - 1e-6))  # the first step at or after it
                continue
            m = reader.deserialize(raw, c.msgtype)
            k = round((m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec) * 1000)
            named = part in m.constraint.split(",") or f"{c.topic.split('/')[2]}:{m.constraint}" == part
            if named and c.topic not in first:
                first[c.topic] = k
    return effective, first


def test_a_teams_rejected_parameters_change_nothing_anywhere_and_a_switch_takes_every_member(tmp_path):
    nodes = td.Nodes(tmp_path, duration=120.0, scenario=_unscheduled(tmp_path))
    try:
        bad = [
            ("/arm1_controller", "edges.bases.constraint", "square", "edges.bases"),
            ("/base2_controller", "edges.base1_arm1.constraints.circle.radius", "0.0", "radius"),
            ("/base1_controller", "edges.base2_arm2.constraint", "circle", "edges.base2_arm2"),
            ("/arm2_controller", "edges.base1_arm1.constraints.circle.radius", ".nan", "radius"),
            ("/arm2_controller", "edges.no_such_edge.constraint", "line", ""),
        ]
        res = td._client(CONTROLLERS, NAMES, [b[:3] for b in bad])
        for (_node, name, value, why), (code, message) in zip(bad, res["sets"], strict=True):
            assert code == 2 and message.startswith("Setting parameter failed"), (name, value, message)
            assert why in message, message
        assert res["after"] == res["before"]  # on every member
        assert all(row == res["before"][0] for row in res["before"])  # (the team's one config)
        assert res["before"][0][:3] == ["line", "periodic", "line"]
        # a switch of base1_arm1 set on base2's controller (not one of its members), at an arbitrary moment
        wait_for_clock(2.0, timeout=120)
        code, message = td._client(CONTROLLERS[1:2], [], [("/base2_controller", NAMES[0], "circle")])["sets"][0]
        assert code == 0, message
        end = time.monotonic() + 30.0
        while any(row[0] != "circle" for row in td._get_each(CONTROLLERS, NAMES[:1])):
            assert time.monotonic() < end, "a member never took the switch"
            time.sleep(0.5)
        wait_for_clock(clock_now() + 1.0, timeout=120)
        assert nodes.stop() == 0
        err = nodes.proc.stderr.read()
        assert "Traceback" not in err, err
    finally:
        if nodes.proc.poll() is None:
            nodes.proc.kill()
    effective, first = _switches(nodes.bag, "base1_arm1:circle")
    assert len(effective) == 1 and min(effective) > 2000, effective  # one switch, after the moment it was set
    (at,) = effective
    assert sorted(first) == ["/arm1/sync_status", "/arm2/sync_status", "/edges/base1_arm1/status"], first
    assert len(set(first.values())) == 1, first  # every member runs it from the same control step
    assert 0 <= min(first.values()) - at <= 1, (at, first)  # (the step its announcement named, or the next)
