"""What a user sees at the terminal when they press Ctrl-C: the terminal sends SIGINT to the whole
process group (the launcher and every node at once). Driven through a real pseudo-terminal that
receives ^C (\\x03): no traceback, no FATAL, no process left, the exit code of the docs."""

from __future__ import annotations

import os
import pty
import select
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

RUNNING_S = 8.0  # [s] from the command's first line to ^C: the nodes are up and stepping (start-up ~2.5 s)


def _session_members(sid: int) -> list[int]:
    """Processes of session `sid` still alive (the pty's child leads its own session)."""
    alive = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":  # session id; a zombie is gone already
            alive.append(int(stat.parent.name))
    return alive


def _ctrl_c_in_a_terminal(args: list[str], first_line: str) -> tuple[str, int, list[int]]:
    pid, fd = pty.fork()
    if pid == 0:  # the child: the command, on the pty as its controlling terminal
        os.execv(sys.executable, [sys.executable, "-m", "spfp_bringup.cli", *args])
    out, sent_at, deadline = b"", None, time.monotonic() + 240
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([fd], [], [], 0.2)
            if ready:
                try:
                    data = os.read(fd, 4096)
                except OSError:  # the terminal's other side closed: every process is gone
                    break
                if not data:
                    break
                out += data
            if sent_at is None and first_line.encode() in out:
                sent_at = time.monotonic() + RUNNING_S
            if sent_at is not None and time.monotonic() >= sent_at:
                os.write(fd, b"\x03")  # what the terminal turns into SIGINT for the foreground group
                sent_at = float("inf")
        _, status = os.waitpid(pid, 0)
        # the terminal closed on every process's side (EOF above): one still alive has let it go but not ended
        left = _session_members(pid)
    finally:
        os.close(fd)
    assert sent_at == float("inf"), f"the command never printed {first_line!r}: {out.decode(errors='replace')}"
    return out.decode(errors="replace"), os.waitstatus_to_exitcode(status), left


@pytest.mark.parametrize(
    ("args", "first_line", "code"),
    [
        (["launch", "--nominal", "--duration", "120"], "Ctrl-C stops", 0),
        (["launch", "--nominal", "--duration", "120", "--record", "REC"], "Ctrl-C stops", 0),
        (["demo", "--duration", "120", "--no-figures"], "spfp demo (3 nodes", 130),
    ],
    ids=["launch", "launch-record", "demo"],
)
def test_ctrl_c_in_a_terminal_ends_every_process_quietly(args, first_line, code, tmp_path):
    if args[0] == "demo":
        args = [*args, "--out", str(tmp_path / "demo")]
    args = [str(tmp_path / "rec") if a == "REC" else a for a in args]
    text, exit_code, left = _ctrl_c_in_a_terminal(args, first_line)
    assert "Traceback" not in text and "FATAL" not in text and "ERROR" not in text, text
    assert exit_code == code, text
    assert left == [], f"processes left: {left}"
    lines = [ln for ln in text.replace("\r", "\n").splitlines() if ln.strip() and ln.strip() != "^C"]
    assert any("interrupted" in ln for ln in lines), text
    # every process ends by its own exit(0) on the terminal's SIGINT, whatever the launcher sends after it
    (codes,) = [ln.split("exit codes: ", 1)[1] for ln in lines if "exit codes: " in ln]
    exits = dict(item.rsplit(" ", 1) for item in codes.split(", "))
    assert {"unicycle_controller", "manipulator_controller", "plant_sim"} <= set(exits), codes
    assert all(c == "0" for c in exits.values()), codes
    assert all(ln.startswith(("spfp ", "simulate ", "^Cspfp ", "recorded ")) for ln in lines), text  # nothing else
