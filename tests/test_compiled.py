"""The mypyc-compiled core (src/spfp_core/setup.py, SPFP_COMPILE=1 by ./spfp) is in use and computes bit for
bit what the Python sources compute. Both runs integrate the arm with Pinocchio (SPFP_PLANT=pinocchio): the
C plant beside the compiled modules is compared with Pinocchio in tests/test_serial_aba.py."""

from __future__ import annotations

import importlib
import json
import os
import shutil
import subprocess
import sys
import textwrap
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ROOT / "src" / "spfp_core" / "spfp_core"


def compiled_modules(package: str = "spfp_core") -> list[str]:
    """The COMPILED list of a package's setup.py (read, not imported: setup.py runs setup())."""
    text = (ROOT / "src" / package / "setup.py").read_text()
    block = text[text.index("COMPILED = [") : text.index("]", text.index("COMPILED = ["))]
    return [w.strip(' "\n,') for w in block.split("[", 1)[1].split(",") if w.strip(' "\n,')]


RUN = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    import spfp_core.geometry.curve
    from spfp_core.runs.embedded import EmbeddedRun
    from spfp_core.runs.scenario import load_scenario
    from dataclasses import replace
    sc = load_scenario(sys.argv[1]).with_options(duration=2.0)
    if sys.argv[3] == "all":  # every constraint of the scenario in turn, the disturbance observer on
        names = list(sc.constraints)
        sched = tuple((0.75 * i, n) for i, n in enumerate(names))
        sc = sc.with_options(
            duration=0.75 * len(names), schedule=sched, arm_gains=replace(sc.arm_gains, observer_bandwidth=100.0)
        )
    log = EmbeddedRun(sc).run()
    np.save(sys.argv[2], log.data)
    print(json.dumps({"curve": spfp_core.geometry.curve.__file__}))
    """
)


@pytest.mark.skipif(os.environ.get("SPFP_COMPILE") != "1", reason="built without SPFP_COMPILE=1 (pure Python)")
def test_the_per_step_modules_are_the_compiled_ones():
    names = compiled_modules()
    assert len(names) >= 10 and "geometry.curve" in names and "runs.embedded" in names
    codecs = compiled_modules("spfp_ros")
    assert codecs == ["cdr", "cdr_write"]
    for name in (
        [f"spfp_core.{n}" for n in names] + [f"spfp_ros.{n}" for n in codecs] + ["spfp_core.robots.arm._serial_aba"]
    ):
        mod = importlib.import_module(name)
        assert mod.__file__.endswith(tuple(EXTENSION_SUFFIXES)), f"{name} is {mod.__file__}"


@pytest.mark.parametrize("variant", ["paper", "all"])
def test_compiled_and_pure_python_runs_are_identical(tmp_path, variant):
    """The paper's first 2 s, and 0.75 s of each constraint in turn with the disturbance observer on."""
    from conftest import paper_scenario_path

    # the pure-Python package: the sources alone (no extension module beside them)
    pure = tmp_path / "pure"
    shutil.copytree(SOURCES, pure / "spfp_core", ignore=shutil.ignore_patterns("*.so", "__pycache__"))
    script = tmp_path / "run.py"
    script.write_text(RUN)
    out = {}
    for label, extra in (("installed", []), ("pure", [str(pure)])):
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([*extra, env.get("PYTHONPATH", "")])
        env["SPFP_PLANT"] = "pinocchio"
        res = subprocess.run(
            [sys.executable, str(script), str(paper_scenario_path()), str(tmp_path / f"{label}.npy"), variant],
            capture_output=True, text=True, timeout=300, env=env,
        )  # fmt: skip
        assert res.returncode == 0, res.stderr
        out[label] = json.loads(res.stdout.strip().splitlines()[-1])["curve"]
    assert out["pure"].startswith(str(pure)) and out["pure"].endswith(".py")
    a, b = np.load(tmp_path / "installed.npy"), np.load(tmp_path / "pure.npy")
    assert a.shape == b.shape and a.shape[0] >= 2001
    assert np.array_equal(a, b), f"max difference {np.max(np.abs(a - b))}"
