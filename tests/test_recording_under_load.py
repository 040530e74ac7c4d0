"""A live recording on a loaded host (one core kept busy by a loop this test starts and stops, as on this
host's slow days): in lockstep the run waits for its recorder, so the bag holds every message of every step,
composed or as three processes; in realtime, where the clock does not wait, the losses the recorder reports
are the gaps the bag has."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from spfp_bags.bag_compare import ANSWER_TOPICS, STATE_TOPICS, missing_steps, stamp_gaps
from spfp_bags.bag_read import bag_recording

pytestmark = pytest.mark.ros

DURATION = 5.0  # [s] 5000 steps at 1 kHz (without the wait for the recorder, such a run lost about 12 %)
DT_NS = 1_000_000
BUSY_S = 600  # [s] the busy loop ends by itself at the latest after this (the test stops it first)


@pytest.fixture(scope="module")
def busy_core():
    """One core kept busy for the module's runs."""
    loop = subprocess.Popen(
        [sys.executable, "-c", f"import time\nend = time.time() + {BUSY_S}\nwhile time.time() < end: pass"]
    )
    try:
        yield
    finally:
        loop.kill()
        loop.wait()


def _launch(out: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "spfp_bringup.cli", "launch", "--nominal", "--duration", str(DURATION)]
    return subprocess.run([*cmd, "--record", str(out), *args], capture_output=True, text=True, timeout=400)


@pytest.mark.parametrize("how", [["--composed"], []], ids=["composed", "three-processes"])
def test_a_lockstep_recording_on_a_loaded_host_holds_every_message_of_every_step(busy_core, tmp_path, how):
    res = _launch(tmp_path / "bag", *how)
    assert res.returncode == 0, res.stderr
    steps = int(round(DURATION * 1e9 / DT_NS))
    assert missing_steps(tmp_path / "bag", steps, DT_NS, last_answered=True) == dict.fromkeys(
        STATE_TOPICS + ANSWER_TOPICS, 0
    )
    rec = bag_recording(tmp_path / "bag")
    assert rec == {"complete": True, "missing_steps": {}, "period_s": pytest.approx(1e-3), "lockstep": True}
    assert "spfp launch: recorder: every step of every stream recorded (no gap)" in res.stderr
    # the plant ends once the recorder holds the last step; the controllers are stopped then, not left to
    # report the plant lost
    assert "no plant state" not in res.stderr, res.stderr


def test_a_realtime_recording_on_a_loaded_host_reports_the_gaps_the_bag_has(busy_core, tmp_path):
    res = _launch(tmp_path / "bag", "--mode", "realtime", "--control-rate", "1000")
    assert res.returncode == 0, res.stderr
    rec = bag_recording(tmp_path / "bag")
    assert rec is not None and rec["period_s"] == pytest.approx(1e-3)
    found = {t: stamp_gaps(tmp_path / "bag", t, DT_NS) for t in STATE_TOPICS + ANSWER_TOPICS}
    assert rec["missing_steps"] == {t: n for t, n in sorted(found.items()) if n}
    assert rec["complete"] is (not any(found.values()))
    line = next(ln for ln in res.stderr.splitlines() if ln.startswith("spfp launch: recorder: "))
    # a plant state missing is a loss; a controller's answer missing may also never have been sent
    assert ("LOST" in line) is any(found[t] for t in STATE_TOPICS)
    assert ("steps missing from the controllers' streams" in line) is any(found[t] for t in ANSWER_TOPICS)
    assert ("every step of every stream recorded" in line) is rec["complete"]
    info = subprocess.run([sys.executable, "-m", "spfp_bringup.cli", "bag", "info", str(tmp_path / "bag")],
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    assert info.returncode == 0 and f"Recording:         {line.split('recorder: ', 1)[1]}" in info.stdout
    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert json.loads(meta["custom_data"]["spfp.recording"]) == rec
