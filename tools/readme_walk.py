"""Follow the README as a new user would: every command of its ```bash blocks, in order, in a fresh clone.

    python3 tools/readme_walk.py [--here] [--with-test] [--keep]

Each command runs as written, from the clone's root, in a shell. What runs until stopped is stopped as a
terminal would (SIGINT to its process group): `./spfp launch` runs in the background (the next commands talk
to it; a command naming the folder it records, or playing a bag, waits for it to end), `topic hz` gets 3 s,
`bag record` 5 s.
`ros2 ...` is skipped where ros2cli is not installed, `./spfp test` unless --with-test (CI runs it).
Every command must exit 0 (SIGINT-stopped ones: 0 or 130) with no traceback. Prints one line per
command and exits 1 if any failed. --here: this checkout instead of a fresh clone; --keep: keep the clone.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STOP_AFTER = {"topic hz": 3.0, "bag record": 5.0}  # [s] then Ctrl-C


def readme_commands(text: str) -> list[str]:
    cmds, inside = [], False
    for line in text.splitlines():
        if line.startswith("```"):
            inside = line.strip() == "```bash" and not inside
            continue
        if inside and line.strip():
            cmds.append(re.sub(r"\s+#.*$", "", line).strip())
    return cmds


class Walk:
    def __init__(self, where: Path) -> None:
        self.where = where
        self.env = {**os.environ, "ROS_DOMAIN_ID": str(150 + os.getpid() % 80)}
        self.background: list[tuple[str, subprocess.Popen, float]] = []
        self.results: list[tuple[str, str, float]] = []

    def _start(self, cmd: str) -> subprocess.Popen:
        return subprocess.Popen(
            ["bash", "-c", cmd], cwd=self.where, env=self.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, start_new_session=True,
        )  # fmt: skip

    def _judge(self, cmd: str, proc: subprocess.Popen, out: str, t0: float, ok_codes: tuple[int, ...]) -> None:
        code = proc.returncode
        bad = code not in ok_codes or "Traceback" in out
        verdict = f"FAIL (exit {code})" if bad else f"ok (exit {code})"
        self.results.append((cmd, verdict, time.monotonic() - t0))
        print(f"  {verdict:14s} {time.monotonic() - t0:6.1f} s  {cmd}", flush=True)
        if bad:
            print("    " + "\n    ".join(out.strip().splitlines()[-15:]), flush=True)

    def _wait_for(self, cmd: str) -> None:
        """A background launch whose output folder `cmd` names, or any when `cmd` plays a bag (into its
        topics, otherwise): wait for its end first."""
        for bg in list(self.background):
            name, proc, t0 = bg
            folder = re.search(r"--record (\S+)", name)
            if (folder and folder.group(1) in cmd) or "bag play" in cmd:
                out, _ = proc.communicate(timeout=900)
                self._judge(name, proc, out, t0, (0,))
                self.background.remove(bg)

    def run(self, cmd: str, with_test: bool) -> None:
        if cmd.startswith("ros2 ") and shutil.which("ros2") is None:
            self.results.append((cmd, "skipped (no ros2cli)", 0.0))
            print(f"  {'skipped':14s} {'':8s}  {cmd} (no ros2cli here)", flush=True)
            return
        if cmd.startswith("./spfp test") and not with_test:
            self.results.append((cmd, "skipped", 0.0))
            print(f"  {'skipped':14s} {'':8s}  {cmd} (CI runs it; --with-test)", flush=True)
            return
        self._wait_for(cmd)
        t0 = time.monotonic()
        proc = self._start(cmd)
        if re.match(r"\./spfp launch(?! --replay)", cmd):
            self.background.append((cmd, proc, t0))
            print(f"  {'started':14s} {'':8s}  {cmd} (in the background)", flush=True)
            time.sleep(8.0)  # the team up before the commands that talk to it
            return
        stop = next((s for k, s in STOP_AFTER.items() if k in cmd), None)
        if stop is not None:
            time.sleep(stop)
            os.killpg(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=900)
        self._judge(cmd, proc, out, t0, (0, 130) if stop is not None else (0,))

    def finish(self) -> int:
        for name, proc, t0 in self.background:
            out, _ = proc.communicate(timeout=900)
            self._judge(name, proc, out, t0, (0,))
        failed = [r for r in self.results if r[1].startswith("FAIL")]
        print(f"{len(self.results)} commands, {len(failed)} failed")
        return 1 if failed else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--here", action="store_true", help="walk this checkout, not a fresh clone")
    ap.add_argument("--with-test", action="store_true", help="also run ./spfp test")
    ap.add_argument("--keep", action="store_true", help="keep the clone")
    args = ap.parse_args()
    cmds = readme_commands((ROOT / "README.md").read_text())
    tmp = None
    where = ROOT
    if not args.here:
        tmp = Path(tempfile.mkdtemp(prefix="spfp-readme-"))
        where = tmp / "spfp"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(where)], check=True)
    print(f"the README's {len(cmds)} commands in {where}:", flush=True)
    walk = Walk(where)
    try:
        for cmd in cmds:
            walk.run(cmd, args.with_test)
        return walk.finish()
    finally:
        if tmp is not None and not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
