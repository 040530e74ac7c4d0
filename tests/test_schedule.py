"""The launcher's schedule applier (spfp_bringup/schedule.py) on its own: it subscribes to /clock, which
the plant waits for before step 0, only once it has found the controllers' parameter service, or after
FIND_S without it, saying so."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.ros

_PROBE = """
import json, time
import spfp_bringup.schedule as s
s.FIND_S = 1.0
a = s.ScheduleApplier(((5.0, "circle"),))
t0 = time.monotonic()
early = []
while time.monotonic() - t0 < 6.0 and a.node.count_subscribers("/clock") == 0:
    a.spin_once(0.05)
    if time.monotonic() - t0 < 0.9:
        early.append(a.node.count_subscribers("/clock"))
print(json.dumps({"after_s": time.monotonic() - t0, "early": max(early), "warnings": a.warnings}))
a.close()
"""


def test_without_the_service_the_run_is_let_start_after_the_bound_with_a_warning():
    res = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["early"] == 0  # not subscribed while it may still find the service
    assert 1.0 <= out["after_s"] < 6.0, out
    assert len(out["warnings"]) == 1 and "/manipulator_controller" in out["warnings"][0], out
