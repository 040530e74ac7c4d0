"""`./spfp launch` of a team scenario: the plant simulator and one controller process per member
(/<member>_controller, the unicycle's or the arm's executable with its `member` parameter), each edge's
scheduled switches through the last member's parameter service (`edges.<edge>.constraint`, as the embedded
run asks them), and launch.py's supervision, recorder and clean stop."""

from __future__ import annotations

import os
import subprocess
import sys
from typing import Any

from spfp_core.runs.team_scenario import TeamScenario

from .hosts import HostNetwork, host_env
from .launch import (
    Launch,
    LaunchOptions,
    _die_with_parent,
    _die_with_parent_niced,
    _params,
    addressed,
    executable,
    run_launch,
)

EXECUTABLES = {"unicycle": ("spfp_unicycle", "controller"), "manipulator": ("spfp_manipulator", "controller")}


def controller_name(member: str) -> str:
    return f"{member}_controller"


def team_schedule(team: TeamScenario, end: float) -> tuple[tuple[float, dict[str, str]], ...]:
    """Each switch of the schedule after t = 0 and before `end` [s]: (its time, the parameters
    `edges.<edge>.constraint` of the edges it changes)."""
    out, before = [], team.presets_at(0.0)
    for t, presets in team.states()[1:]:
        changed = {f"edges.{e}.constraint": name for e, name in presets.items() if before.get(e) != name}
        before = presets
        if 0.0 < t < end and changed:
            out.append((t, changed))
    return tuple(out)


class TeamLaunch(Launch):
    """The processes of a team's run: the plant, a controller per member, the recorder."""

    def __init__(self, opts: LaunchOptions, team: TeamScenario) -> None:
        for option, on in (("--replay", opts.replay is not None), ("--view", opts.view_port is not None)):
            if on:
                raise ValueError(f"{option} is not available for a team scenario yet")
        if opts.composed and opts.hosts:
            raise ValueError("--composed puts the team in one process: --hosts puts each member on a host of its own")
        super().__init__(opts, team)  # type: ignore[arg-type]
        self.team = team
        self.net: HostNetwork | None = None  # --hosts: made by start, removed by stop
        self._lost: list[str] = []  # the members' controllers that exited while the run went on
        if opts.hosts:
            self._env = host_env(dict(os.environ))

    def member_names(self) -> list[str]:
        return list(self.team.names)

    def streams(self) -> list[str]:
        """The stream topics of the run: /clock, each member's state, command and path state, each arm's
        status, each edge's status."""
        from spfp_ros.topics import CLOCK, member_topics

        out = [CLOCK]
        for m in self.team.members:
            t = member_topics(m.name, m.kind)
            out += [f"/{t.state}", f"/{t.cmd}", f"/{t.path}"]
            if m.kind == "manipulator":  # (an arm's controller publishes its status, a unicycle's does not)
                out.append(f"/{m.name}/sync_status")
        out += [f"/edges/{e.name}/status" for e in self.team.edges]
        return sorted(out)

    def recorded_topics(self) -> list[str]:
        from spfp_ros.topics import SCENARIO

        return [*self.streams(), SCENARIO, *self.opts.record_extra]

    def applier(self, schedule: tuple) -> Any:  # noqa: ANN401
        from .schedule import ScheduleApplier

        first = {f"edges.{e}.constraint": name for e, name in self.team.presets_at(0.0).items()}
        controllers = tuple(f"/{controller_name(n)}" for n in self.team.names)
        return ScheduleApplier(schedule, initial=first, target=controllers[-1], controllers=controllers)

    def start(self) -> None:
        """Every process at once; with --hosts each on its host (the plant on `plant`, each member on the host
        of its name, the recorder on `rec`) and this launcher's own node (the schedule) on `launch`."""
        if self.opts.summary_file is not None:  # its appearance is the end of this run (plant_done)
            self.opts.summary_file.unlink(missing_ok=True)
        if self.opts.hosts:
            names = ["launch", "plant", *map(self._host, self.team.names), *(["rec"] if self.opts.record else [])]
            self.net = HostNetwork(names).__enter__()
            self.net.join("launch")
        if self.opts.record:
            niced = self.opts.mode == "lockstep"
            self._start("recorder", "rec", self.recorder_command(), _die_with_parent_niced if niced else None)
        if self.opts.composed:  # one process for the team, supervised as the plant (its end is the run's)
            self._start("plant_sim", "plant", self.composed_command())
            print(f"spfp launch: a team of {len(self.team.members)} in one process: {', '.join(self.team.names)}",
                  file=sys.stderr)  # fmt: skip
            return
        plant = [executable("spfp_sim", "plant_sim"), *_params(self.opts, self.team, "plant_sim")]
        self._start("plant_sim", "plant", plant)
        for m in self.team.members:
            name = controller_name(m.name)
            args = [*self.member_params(m), "-r", f"__node:={name}"]
            self._start(name, self._host(m.name), [executable(*EXECUTABLES[m.kind]), *args])
        where = f" on {len(self.net.ns) - 1} hosts of this machine ({self.net.switch})" if self.net else ""
        print(f"spfp launch: a team of {len(self.team.members)}: {', '.join(self.team.names)}{where}", file=sys.stderr)

    def failed(self, now: float = 0.0) -> str | None:
        """A member's controller that exits once the run has begun (`now` > 0: the launch has seen the
        plant's clock) does not end it: the team goes on without it (its robot on its safe input,
        docs/team-law.md), said once and in the exit code at the end. Before that (the plant waits for every
        member to start), any exit ends the run."""
        members = {controller_name(n) for n in self.team.names}
        if not now > 0.0:
            return super().failed(now)
        for m in self.team.members:
            name = controller_name(m.name)
            p = self.procs.get(name)
            if p is not None and p.poll() is not None and name not in self._lost:
                self._lost.append(name)
                self.notes.append(f"{name} exited with code {p.returncode}: the team goes on without {m.name}")
        for name, p in self.procs.items():
            if name not in members and name != "plant_sim" and p.poll() is not None:
                return f"{name} exited with code {p.returncode}"
        return None

    def ended_early(self) -> list[str]:
        return list(self._lost)

    def member_params(self, m: Any) -> list[str]:  # noqa: ANN401
        """Member `m`'s controller's ROS arguments: the launch's parameters and its `member`."""
        args = _params(self.opts, self.team, controller_name(m.name)) + ["-p", f"member:={m.name}"]
        if m.kind == "manipulator" and self.opts.observer:
            args += ["-p", f"observer_bandwidth:={float(self.opts.observer)}"]
        return args

    def composed_command(self) -> list[str]:
        """spfp_bringup.composed with every member's controller and the plant, each node's parameters
        addressed to it."""
        team = ",".join(f"{m.name}:{m.kind}" for m in self.team.members)
        out = [sys.executable, "-m", "spfp_bringup.composed", "--team", team, "--ros-args"]
        for m in self.team.members:
            out += addressed(self.member_params(m), controller_name(m.name))
        out += addressed(_params(self.opts, self.team, "plant_sim"), "plant_sim")
        return out + ["--log-level", "warn" if self.opts.quiet else "info"]

    @staticmethod
    def _host(member: str) -> str:
        """A member's host: its name, unless that is one of the launch's own hosts."""
        return f"member_{member}" if member in ("launch", "plant", "rec") else member

    def _start(self, name: str, host: str, argv: list[str], preexec: Any = None) -> None:
        cmd = self.net.command(host, argv) if self.net is not None else argv
        self.procs[name] = subprocess.Popen(cmd, env=self.env(), preexec_fn=preexec or _die_with_parent)

    def stop(self, timeout: float = 10.0) -> dict[str, int | None]:
        try:
            return super().stop(timeout)
        finally:
            if self.net is not None:
                self.net.__exit__()
                self.net = None


def run_team_launch(opts: LaunchOptions, team: TeamScenario, timeout: float | None = None) -> int:
    """launch.run_launch of a team: its processes and its schedule."""
    schedule = team_schedule(team, opts.duration or team.duration)
    return run_launch(opts, team, timeout, launch_of=TeamLaunch, schedule=schedule)
