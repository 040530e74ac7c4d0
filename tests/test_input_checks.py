"""Every option and scenario override of demo, launch and sweep is checked before anything starts: one line
naming the option, exit 2, no output folder, no run. The runs themselves are replaced by stand-ins that fail
the test if reached, so the checks are proved to come first."""

from __future__ import annotations

from pathlib import Path

import pytest

from spfp_bringup import bench, cli, launch, run_embedded, sweep


@pytest.fixture()
def nothing_runs(monkeypatch):  # noqa: ANN001, ANN201
    def started(*_args, **_kw):  # noqa: ANN002, ANN003, ANN202
        raise AssertionError("a run started before its input was checked")

    monkeypatch.setattr(launch, "run_launch", started)
    monkeypatch.setattr(run_embedded, "run_embedded", started)
    monkeypatch.setattr(sweep, "run_sweep", started)
    monkeypatch.setattr(bench, "run_bench", started)


BAD = [
    (["demo", "--seed", "-3"], "--seed: must be an integer >= 0, got -3"),
    (["demo", "--embedded", "--seed", "-3"], "--seed: must be an integer >= 0, got -3"),
    (["launch", "--seed", "-3", "--duration", "3"], "--seed: must be an integer >= 0, got -3"),
    (["sweep", "--first-seed", "-3", "--seeds", "1"], "--first-seed: must be an integer >= 0, got -3"),
    (["demo", "--embedded", "--duration", "0"], "--duration must be > 0"),
    (["demo", "--control-rate", "-5"], "--control-rate must be > 0"),
    (["launch", "--observer", "-1"], "--observer must be in (0, 1000] rad/s"),
    (["launch", "--view", "70000"], "--view must be a port in 1..65535, got 70000"),
    (["demo", "--view", "0"], "--view must be a port in 1..65535, got 0"),
    (["sweep", "--jobs", "0"], "--jobs must be at least 1"),
    (["bench", "--team", "-2"], "--team must be >= 0 s (0: not measured), got -2.0"),
    (["bench", "--lockstep", "nan"], "--lockstep must be >= 0 s (0: not measured), got nan"),
    (["bench", "--runs", "0"], "--runs must be >= 1, got 0"),
    (["bench", "--duration", "0"], "--duration must be > 0 s, got 0.0"),
]


@pytest.mark.parametrize(("argv", "message"), BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_line_and_exit_2_before_anything_is_created(argv, message, nothing_runs, tmp_path, capsys):  # noqa: ANN001
    out = tmp_path / "out"
    extra = [] if argv[0] in ("launch", "bench") else ["--out", str(out)]
    assert cli.main([*argv, *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0] == f"spfp {argv[0]}: error: {err[0].split(': error: ', 1)[1]}"
    assert message in err[0]
    assert not out.exists()


def test_an_override_that_breaks_the_scenario_is_named_by_its_option_before_the_run(nothing_runs, tmp_path, capsys):  # noqa: ANN001
    # the file's observer bandwidth (50 rad/s) is fine at 1 kHz and above a control rate of 40 Hz
    sc = Path(cli.default_scenario()).read_text().replace("pitch: 0.0", "pitch: 0.0\n    observer_bandwidth: 50.0")
    path = tmp_path / "sc.yaml"
    path.write_text(sc)
    code = cli.main(
        ["demo", "--embedded", "--scenario", str(path), "--control-rate", "40", "--out", str(tmp_path / "o")]
    )
    assert code == 2
    assert "observer_bandwidth 50 rad/s is above the control rate 40 Hz" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_scenario_as_run_passes_the_file_checks(monkeypatch, tmp_path, capsys):  # noqa: ANN001
    # an override the option checks let through is still caught by the scenario's own checks
    from spfp_core.runs import scenario

    real = scenario.parse_scenario
    calls: list[str] = []

    def strict(data, source=""):  # noqa: ANN001, ANN202
        calls.append(source)
        if data.get("duration") == 7.0:  # stands for a check only the whole scenario can make
            raise scenario.ConfigError("duration", "refused by the scenario's own check")
        return real(data, source)

    monkeypatch.setattr(scenario, "parse_scenario", strict)
    monkeypatch.setattr(run_embedded, "run_embedded", lambda *a, **k: (_ for _ in ()).throw(AssertionError("ran")))
    assert cli.main(["demo", "--embedded", "--duration", "7", "--out", str(tmp_path / "o")]) == 2
    assert "--duration: refused by the scenario's own check" in capsys.readouterr().err
    assert calls and not (tmp_path / "o").exists()
