"""tools/fixup_wheels.py rewrites the wheels' hard-coded include paths, idempotently."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _load():
    spec = importlib.util.spec_from_file_location("fixup_wheels", ROOT / "tools" / "fixup_wheels.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_rewrites_both_paths_once_and_then_changes_nothing(tmp_path, monkeypatch):
    fx = _load()
    venv = tmp_path / "venv"
    cm = venv / "share" / "pkg" / "cmake"
    cm.mkdir(parents=True)
    f = cm / "export_pkg__rosidl_generator_pyExport.cmake"
    f.write_text(f'INTERFACE_INCLUDE_DIRECTORIES "{fx.BUILD_PYTHON_INCLUDE};{fx.BUILD_NUMPY_INCLUDE}"\n')
    inc = tmp_path / "inc"
    npi = tmp_path / "np"
    inc.mkdir()
    npi.mkdir()
    monkeypatch.setattr(fx, "venv_include_dirs", lambda v: (str(inc), str(npi)))
    assert fx.fix_exported_targets(venv) == 1
    assert f.read_text() == f'INTERFACE_INCLUDE_DIRECTORIES "{inc};{npi}"\n'
    assert fx.fix_exported_targets(venv) == 0


def test_the_project_venv_is_fixed():
    fx = _load()
    venv = Path(sys.prefix)
    offenders = [p for p in (venv / "share").glob("*/cmake/*.cmake") if fx.BUILD_PYTHON_INCLUDE in p.read_text()]
    assert offenders == []


def test_its_report_is_a_set_up_line_on_stderr_never_on_stdout(tmp_path, capsys, monkeypatch):
    fx = _load()
    monkeypatch.setattr(fx, "venv_include_dirs", lambda v: (str(tmp_path), str(tmp_path)))
    assert fx.main(["fixup_wheels.py", str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    assert out == "" and err == "[spfp] fixup_wheels: rewrote include paths in 0 CMake file(s)\n"
