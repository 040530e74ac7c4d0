"""Issue 7, the live web view: `./spfp view` beside a running team, driven in headless Chromium (Debian's
chromium, installed by tools/system_deps.sh from `./spfp test`): the page renders (a screenshot that is
not blank, with the robots' colours in it) and the robots' positions update while the page is open."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest
import yaml
from conftest import paper_scenario_path

CHROMIUM = shutil.which("chromium")
pytestmark = [
    pytest.mark.ros,
    pytest.mark.skipif(
        CHROMIUM is None, reason="Debian's chromium is not installed (./spfp test installs it when run as root)"
    ),
]
FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--window-size=1000,700",
]  # fmt: skip


def _chromium(tmp_path, *args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    profile = tmp_path / f"profile{time.monotonic_ns()}"
    return subprocess.run(
        [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True, text=True, timeout=timeout
    )


CLI = [sys.executable, "-m", "spfp_bringup.cli"]


def _short_scenario(tmp_path, duration: float):  # noqa: ANN202
    data = yaml.safe_load(paper_scenario_path().read_text())
    data.update(duration=duration)
    sc = tmp_path / "scenario.yaml"
    sc.write_text(yaml.safe_dump(data))
    return sc


def _url_of(view: subprocess.Popen, timeout: float = 60.0) -> str:
    """The URL `./spfp view` prints first (bounded wait)."""
    import select

    ready, _, _ = select.select([view.stdout], [], [], timeout)
    assert ready, f"./spfp view printed nothing in {timeout} s"
    return re.search(r"http://127\.0\.0\.1:\d+/", view.stdout.readline()).group(0)


def _interrupt(*procs: subprocess.Popen) -> None:
    """Ctrl-C to each, then a bounded wait (killed past it)."""
    for p in procs:
        p.send_signal(2)
    for p in procs:
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()


def _get(url: str) -> dict:
    with urllib.request.urlopen(url, timeout=5) as r:  # noqa: S310 - our own server on 127.0.0.1
        return json.loads(r.read())


@pytest.fixture()
def live(tmp_path):
    """A 40 s lockstep run of the three nodes and `./spfp view --port 0` beside it; yields the page's URL."""
    sc = _short_scenario(tmp_path, 40.0)
    view = subprocess.Popen([*CLI, "view", "--port", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    launch = subprocess.Popen([*CLI, "launch", "--scenario", str(sc), "--nominal"], stderr=subprocess.PIPE, text=True)
    try:
        url = _url_of(view)
        end = time.monotonic() + 60.0
        while time.monotonic() < end:  # until the view has the curves, both robots and a zero set
            scene, state = _get(url + "scene.json"), _get(url + "state.json")
            if scene["curve_a"] and scene["curve_b"] and scene["zero_set"] and state["arm"] and state["unicycle"]:
                break
            time.sleep(0.5)
        else:
            pytest.fail(f"the view never had the whole scene: {scene.keys()}, {state}")
        yield url
    finally:
        _interrupt(launch, view)
    assert view.returncode == 0, view.stderr.read()


def test_the_page_renders_the_scene_and_the_robots_move(live, tmp_path):
    import matplotlib.image as mpimg

    # one page load, about 4 s of it: the page draws each state it polls and says so in its attributes
    dom = _chromium(tmp_path, "--virtual-time-budget=4000", "--dump-dom", live).stdout
    attrs = dict(re.findall(r'data-([a-z-]+)="([^"]*)"', re.search(r"<body[^>]*>", dom).group(0)))
    assert int(attrs["frames"]) >= 5, attrs
    assert float(attrs["t-last"]) > float(attrs["t-first"]), attrs  # simulated time went on under the page
    assert "constraint line" in dom and "frames" in dom and 'data-zero-set="line"' in dom
    # a switch by parameter: the page draws the new constraint's zero set
    rev = _get(live + "state.json")["scene_rev"]
    res = subprocess.run([*CLI, "constraint", "set", "circle"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    end = time.monotonic() + 30.0
    while _get(live + "state.json")["scene_rev"] == rev and time.monotonic() < end:
        time.sleep(0.2)
    dom = _chromium(tmp_path, "--virtual-time-budget=1500", "--dump-dom", live).stdout
    assert 'data-zero-set="circle"' in dom
    first = _chromium(tmp_path, "--virtual-time-budget=2000", "--dump-dom", live).stdout
    time.sleep(1.5)
    second = _chromium(tmp_path, "--virtual-time-budget=2000", "--dump-dom", live).stdout
    pos = [re.search(r'data-unicycle="([^"]+)"', d).group(1) for d in (first, second)]
    assert pos[0] != pos[1], pos  # the unicycle moved between two loads
    shot = tmp_path / "view.png"
    _chromium(tmp_path, "--virtual-time-budget=3000", f"--screenshot={shot}", live)
    img = mpimg.imread(shot)[..., :3]
    assert img.shape[0] > 300 and img.shape[1] > 600
    not_white = np.any(img < 0.9, axis=2).mean()
    blue = np.all(np.abs(img - np.array([0x1F, 0x5F, 0xD6]) / 255) < 0.08, axis=2).sum()
    orange = np.all(np.abs(img - np.array([0xE0, 0x7B, 0x00]) / 255) < 0.08, axis=2).sum()
    green = np.all(np.abs(img - np.array([0x2A, 0x9D, 0x2A]) / 255) < 0.08, axis=2).sum()
    assert not_white > 0.01, not_white  # not blank
    assert blue > 30 and orange > 30 and green > 30, (blue, orange, green)  # unicycle, arm, zero set drawn


def test_the_page_shows_a_bag_being_replayed(tmp_path):
    # a bag of the embedded run (10 s at 100 Hz, the 8 topics of a launch's recording, the scenario stored)
    from spfp_bags.bag_write import write_bag

    from spfp_core.runs.embedded import EmbeddedRun
    from spfp_core.runs.scenario import Uncertainty, load_scenario

    sc = _short_scenario(tmp_path, 10.0)
    bag = tmp_path / "bag"
    write_bag(EmbeddedRun(load_scenario(sc).with_options(uncertainty=Uncertainty())).run(), bag, sc.read_text(), 10)
    view = subprocess.Popen(
        [*CLI, "view", "--port", "0", "--bag", str(bag)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    play = subprocess.Popen([*CLI, "bag", "play", str(bag)], stderr=subprocess.PIPE, text=True)
    try:
        url = _url_of(view)
        scene = _get(url + "scene.json")
        assert len(scene["curve_a"]) == 401 and len(scene["curve_b"]) == 401  # from the bag's scenario
        end = time.monotonic() + 30.0
        while time.monotonic() < end and not (_get(url + "state.json")["arm"] and _get(url + "scene.json")["zero_set"]):
            time.sleep(0.3)
        dom = _chromium(tmp_path, "--virtual-time-budget=2500", "--dump-dom", url).stdout
        attrs = dict(re.findall(r'data-([a-z-]+)="([^"]*)"', re.search(r"<body[^>]*>", dom).group(0)))
        assert int(attrs["frames"]) >= 5 and float(attrs["t-last"]) > float(attrs["t-first"]), attrs
    finally:
        _interrupt(play, view)
    assert view.returncode == 0, view.stderr.read()
