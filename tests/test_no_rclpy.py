"""The core library never imports rclpy (nodes are thin wrappers around it), nor ament: its scenarios and the
paper's arm are its own package data."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import spfp_core


def test_importing_every_core_module_does_not_import_rclpy():
    mods = [m.name for m in pkgutil.walk_packages(spfp_core.__path__, "spfp_core.")]
    assert len(mods) >= 40 and "spfp_core.robots.arm.control" in mods
    code = "import sys\n" + "".join(f"import {m}\n" for m in mods) + "print('rclpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "False"


def test_core_sources_never_mention_an_rclpy_or_ament_import():
    from pathlib import Path

    for path in Path(spfp_core.__file__).parent.rglob("*.py"):
        text = path.read_text()
        assert "import rclpy" not in text and "from rclpy" not in text, path
        assert "ament_index_python" not in text, path


def test_the_paper_scenario_and_its_arm_load_without_ament():
    """ament_index_python made unimportable: the scenario, its URDF and the embedded run's models still load."""
    code = (
        "import sys\nsys.modules['ament_index_python'] = None\n"
        "from spfp_core.runs.scenario import default_scenario_path, load_scenario, validate_geometry\n"
        "sc = load_scenario(default_scenario_path())\nvalidate_geometry(sc)\n"
        "print(sc.urdf.name, sc.urdf.is_file(), sys.modules['ament_index_python'])"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "spfp_arm.urdf True None"
