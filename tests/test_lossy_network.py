"""A lossy network (docs/faults.md): the three nodes on three test hosts (network namespaces made here,
with their own addresses behind a bridge), realtime at 200 Hz, with random packet loss on every node's
input (iptables' statistic match). A recorder on a fourth host, without loss, sees everything. Both robots
must stay within 1 mm of their paths and G must stay bounded. (Delay, bursts and reordering, which this
kernel cannot make without netem, in simulated time: test_team_faults.py.)"""

from __future__ import annotations

import json
import os
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import paper_scenario_path
from netns import DDS_ENV, TestNetwork, unavailable
from spfp_bags.bag_read import read_trace

from spfp_bringup.launch import NODES, Launch, LaunchOptions, _die_with_parent, _params, executable
from spfp_core.runs.metrics import distances
from spfp_core.runs.scenario import Uncertainty, load_scenario

WHY = unavailable()
pytestmark = [pytest.mark.ros, pytest.mark.skipif(WHY is not None, reason=f"no test network: {WHY}")]

# DDS over the namespaces' own network: UDP only (shared memory would bypass the network), discovery on
# the subnet (multicast)
ENV = {**os.environ, **DDS_ENV}
HOST = {"unicycle_controller": "uni", "manipulator_controller": "arm", "plant_sim": "plant"}


def _scenario(tmp_path: Path, duration: float) -> Path:
    data = yaml.safe_load(paper_scenario_path().read_text())
    data.update(duration=duration, control_rate=200.0, record_rate=200.0)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def run_on_test_network(tmp_path: Path, loss: float, duration: float = 10.0) -> dict:
    sc_path = _scenario(tmp_path, duration)
    sc = load_scenario(sc_path)
    bag = tmp_path / "bag"
    opts = LaunchOptions(sc_path, mode="realtime", nominal=True, record=bag)
    procs: list[subprocess.Popen] = []
    with TestNetwork(["plant", "uni", "arm", "rec"]) as net:
        for host in ("plant", "uni", "arm"):
            net.drop_input(host, loss)
        rec = Launch(opts, sc).recorder_command()  # the launch's (the plant waits for its ~/ready)
        try:
            procs.append(subprocess.Popen(net.command("rec", rec), env=ENV, preexec_fn=_die_with_parent))
            for node in ("unicycle_controller", "manipulator_controller", "plant_sim"):
                args = _params(opts, sc, node)
                cmd = net.command(HOST[node], [executable(*NODES[node]), *args])
                procs.append(subprocess.Popen(cmd, env=ENV, preexec_fn=_die_with_parent))
            assert procs[-1].wait(timeout=150) == 0, "plant_sim failed"
            dropped = {h: net.dropped(h) for h in ("plant", "uni", "arm")}
        finally:
            for p in procs:
                if p.poll() is None:
                    p.send_signal(signal.SIGINT if p is procs[0] else signal.SIGTERM)
            for p in procs:
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
    tr = read_trace(bag)
    da, db = distances(tr, sc.with_options(uncertainty=Uncertainty()))
    late = tr.status_t > 5.0
    res = {
        "loss": loss,
        "unicycle_max_distance_m": float(np.max(da[tr.odom_t > 4.0])),
        "arm_max_distance_m": float(np.max(db[tr.joint_t > 1.0])),
        "max_abs_g": float(np.max(np.abs(tr.status_g[late]))),
        "max_abs_e_v": float(np.max(np.abs(tr.status_ev[late]))),
        "states": len(tr.odom_t),
        "packets_dropped": dropped,
    }
    print(json.dumps(res))
    return res


def test_both_robots_stay_on_their_paths_under_30_percent_loss(tmp_path):
    res = run_on_test_network(tmp_path, 0.3)
    assert res["states"] > 1500  # the run took place (10 s at 200 Hz, the recorder sees every state)
    assert min(res["packets_dropped"].values()) > 100, res  # the network did lose packets
    assert res["unicycle_max_distance_m"] < 1e-3, res
    assert res["arm_max_distance_m"] < 1e-3, res
    assert res["max_abs_g"] < 0.02, res
