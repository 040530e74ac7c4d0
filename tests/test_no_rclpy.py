"""The core library never imports rclpy (nodes are thin wrappers around it)."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import spfp_core


def test_importing_every_core_module_does_not_import_rclpy():
    mods = [f"spfp_core.{m.name}" for m in pkgutil.iter_modules(spfp_core.__path__)]
    assert len(mods) >= 10
    code = "import sys\n" + "".join(f"import {m}\n" for m in mods) + "print('rclpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "False"


def test_core_sources_never_mention_an_rclpy_import():
    from pathlib import Path

    for path in Path(spfp_core.__file__).parent.glob("*.py"):
        text = path.read_text()
        assert "import rclpy" not in text and "from rclpy" not in text, path
