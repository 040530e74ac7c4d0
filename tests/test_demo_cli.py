"""./spfp demo and ./spfp plot: what a run leaves (bag, metrics.json, figures) and bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest
from rosbags.highlevel import AnyReader
from spfp_bags.topics import TOPICS

pytestmark = pytest.mark.ros


def spfp(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "spfp_bringup.cli", *args], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="module")
def demo_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "run"
    res = spfp("demo", "--embedded", "--out", str(out), "--duration", "3", "--nominal")
    assert res.returncode == 0, res.stderr
    return out, res


def test_demo_leaves_a_bag_with_every_contract_topic_at_every_step(demo_out):
    out, _ = demo_out
    assert (out / "bag" / "metadata.yaml").is_file()
    with AnyReader([out / "bag"]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
        assert counts == {t: 3001 for t in TOPICS}
        assert types == TOPICS
        conn = next(c for c in reader.connections if c.topic == "/unicycle/path_state")
        msgs = [reader.deserialize(raw, conn.msgtype) for _, _, raw in reader.messages(connections=[conn])]
        stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs]
        assert stamps[0] == 0.0 and stamps[-1] == pytest.approx(3.0)
        assert msgs[-1].path_length == pytest.approx(0.41386, abs=1e-5)


def test_demo_writes_metrics_and_five_figures(demo_out):
    out, res = demo_out
    m = json.loads((out / "metrics.json").read_text())
    assert m["plant"] == "nominal" and m["control_rate_hz"] == 1000.0
    assert m["peak_inputs"]["u1_mps2"] > 0 and len(m["peak_inputs"]["tau_Nm"]) == 4
    assert m["sim_real_time_factor"] > 1.0
    figs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert figs == ["fig3_outputs.png", "fig4_distance.png", "fig5_phase.png", "fig6_G.png", "fig7_ev.png"]
    assert all((out / "figures" / f).stat().st_size > 10_000 for f in figs)
    assert "simulated 3 s" in res.stdout


def test_plot_redraws_from_the_bag(demo_out, tmp_path):
    out, _ = demo_out
    res = spfp("plot", str(out / "bag"), "--out", str(tmp_path / "figs"))
    assert res.returncode == 0, res.stderr
    again = json.loads((tmp_path / "figs" / "metrics.json").read_text())
    first = json.loads((out / "metrics.json").read_text())
    assert again["distance_to_path_max_m"] == first["distance_to_path_max_m"]
    assert again["bag"] == str(out / "bag") and again["scenario"].endswith("(the scenario stored in the bag)")


def test_an_existing_output_folder_is_never_overwritten(demo_out):
    out, _ = demo_out
    before = sorted(p.name for p in out.iterdir())
    res = spfp("demo", "--embedded", "--out", str(out), "--duration", "1")
    assert res.returncode == 2 and "never overwritten" in res.stderr
    assert sorted(p.name for p in out.iterdir()) == before


def test_bad_scenario_and_bad_bag_give_exit_code_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("duration: -1\n")
    out = ("--out", str(tmp_path / "o"))
    cases = [
        (("demo", "--scenario", str(bad), *out), "duration"),
        (("plot", str(tmp_path / "nothing"), "--out", str(tmp_path / "f")), "metadata.yaml"),
        (("demo", "--observer", "nan", *out, "--duration", "1"), "--observer must be in"),
        (("demo", "--observer", "5000", *out, "--duration", "1"), "--observer must be in"),  # above 1 / period
        (("demo", "--embedded", "--view", *out, "--duration", "1"), "publishes none"),
        (("demo", "--embedded", "--composed", *out, "--duration", "1"), "--embedded runs none"),
    ]
    with ThreadPoolExecutor(max_workers=3) as ex:  # independent commands: three at a time
        results = list(ex.map(lambda case: spfp(*case[0]), cases))
    for (args, why), res in zip(cases, results, strict=True):
        assert res.returncode == 2 and why in res.stderr, (args, res.stderr)
    assert not (tmp_path / "o").exists()


def test_bag_info_reports_like_ros2_bag_info(demo_out, tmp_path):
    out, _ = demo_out
    res = spfp("bag", "info", str(out / "bag"))
    assert res.returncode == 0, res.stderr
    text = res.stdout
    assert "Storage id:        mcap" in text and "Duration:          3.000000000s" in text
    assert "ROS Distro:        jazzy" in text  # the messages' distribution, as rosbag2 writes it
    assert f"Messages:          {3001 * len(TOPICS)}" in text
    for topic, typ in TOPICS.items():
        assert f"Topic: {topic} | Type: {typ} | Count: 3001 | Serialization Format: cdr" in text
    missing = spfp("bag", "info", str(tmp_path / "nope"))
    assert missing.returncode == 2 and "no such bag folder" in missing.stderr
    # the data file itself, as ros2 bag takes it: the same report; a data file outside its folder: refused
    data_file = spfp("bag", "info", str(out / "bag" / "bag.mcap"))
    assert data_file.returncode == 0 and data_file.stdout == text
    stray = tmp_path / "stray.mcap"
    stray.write_bytes((out / "bag" / "bag.mcap").read_bytes()[:1000])
    for cmd in (
        ("bag", "info", str(stray)),
        ("bag", "play", str(stray)),
        ("plot", str(stray), "--out", str(tmp_path / "p")),
    ):
        res = spfp(*cmd)
        assert res.returncode == 2 and "bag reindex" in res.stderr and "Traceback" not in res.stderr, cmd


def test_usage_errors_name_the_command_and_help_lists_every_command():
    res = spfp("demo", "--seeds", "3")
    assert res.returncode == 2 and "spfp demo: error: unrecognized arguments: --seeds 3" in res.stderr
    res = spfp("constraint", "set", "circle", "--bogus")
    assert res.returncode == 2 and "spfp constraint set: error: unrecognized arguments: --bogus" in res.stderr
    helps = spfp("constraint", "set", "--help").stdout
    assert "a constraint of the running scenario" in helps
    top = spfp("--help").stdout
    for name in ("demo", "sweep", "plot", "bag", "test", "build", "fmt"):
        assert f"\n    {name} " in top, name
    res = spfp("test")
    assert res.returncode == 2 and "run it as ./spfp test" in res.stderr


def test_ctrl_c_on_a_distributed_demo_keeps_the_bag_and_writes_no_metrics(tmp_path):
    """A demo stopped by Ctrl-C ends with 130 and says so: the bag of the run so far is kept (closed), and
    no metrics or acceptance checks are made from a cut run."""
    import signal

    from clock_wait import wait_for_clock

    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "spfp_bringup.cli", "demo", "--out", str(out), "--duration", "60", "--nominal"]
    p = subprocess.Popen([*cmd, "--no-figures"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for_clock(1.0)
        p.send_signal(signal.SIGINT)
        stdout, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    assert "spfp demo: interrupted" in err and "checks" not in stdout, (stdout, err)
    assert (out / "bag" / "metadata.yaml").is_file()
    assert not (out / "metrics.json").exists()


def test_the_command_line_parses_without_importing_the_core():
    # `spfp param set` and the other inspection commands start without numpy and spfp_core (0.5 s here)
    code = (
        "import sys; import spfp_bringup.cli as c; c.build_parser().parse_args(['param', 'set', 'n', 'x', '1'])\n"
        "print(sorted(m for m in ('numpy', 'spfp_core', 'pinocchio') if m in sys.modules))"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.strip() == "[]", (res.stdout, res.stderr)


def test_plot_of_a_short_bag_says_which_checks_do_not_apply(demo_out, tmp_path):
    out, res = demo_out  # 3 s: the paper's windows from 15 s on are beyond it
    assert "nan" not in res.stdout
    na = [ln for ln in res.stdout.splitlines() if ln.strip().startswith("n/a")]
    assert len(na) == 11
    assert all("the run ends at 3 s, within the settling time 15 s" in ln or "no switch recorded" in ln for ln in na)
    assert "no acceptance check applies to this run (3 s" in res.stdout
    again = spfp("plot", str(out / "bag"), "--out", str(tmp_path / "figs"))
    assert again.returncode == 0 and "nan" not in again.stdout and "FAIL" not in again.stdout
    assert "no acceptance check applies" in again.stdout


def test_plot_of_a_bag_without_a_scenario_is_exit_2_with_one_line(demo_out, tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer

    out, _ = demo_out
    bare = tmp_path / "bare"
    with AnyReader([out / "bag"]) as r, Writer(bare, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        kept = [c for c in r.connections if c.topic != "/spfp/scenario"]  # neither custom_data nor the topic
        conns = {c.id: w.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest) for c in kept}
        for conn, t, raw in r.messages(connections=kept):
            w.write(conns[conn.id], t, raw)
    res = spfp("plot", str(bare), "--out", str(tmp_path / "figs"))
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert (
        res.stderr.strip()
        == f"spfp plot: error: {bare}: the bag holds no scenario (custom_data or /spfp/scenario); pass one with "
        "--scenario"
    )


def test_discretization_on_the_command_line_runs_the_sampled_data_law_and_is_stored_with_the_run(tmp_path):
    import yaml
    from spfp_bags.bag_read import bag_scenario_text

    runs = {}
    for how in ("hold", "midpoint"):
        out = tmp_path / how
        res = spfp("demo", "--embedded", "--nominal", "--duration", "30", "--control-rate", "100",
                   "--discretization", how, "--no-figures", "--out", str(out))  # fmt: skip
        assert res.returncode == 0, res.stderr
        assert yaml.safe_load(bag_scenario_text(out / "bag"))["discretization"] == how
        runs[how] = json.loads((out / "metrics.json").read_text())
    # at 100 Hz the sampled-data law is several times closer to G^-1(0) than the held one (test_sampled_data)
    assert runs["midpoint"]["g_max"]["[15, 25)"] * 5 < runs["hold"]["g_max"]["[15, 25)"]
    bad = spfp("demo", "--embedded", "--discretization", "euler")
    assert bad.returncode == 2 and "invalid choice: 'euler'" in bad.stderr
