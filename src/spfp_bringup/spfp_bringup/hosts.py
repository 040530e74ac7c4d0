"""Hosts on this machine (`./spfp launch --hosts`, and the tests' lossy network): network namespaces joined
by veth pairs to a bridge (itself in a namespace of its own, so the host's network is never touched), each
with its own address, DDS between them over UDP as between machines; random packet loss on a host's input
with iptables' statistic match (this kernel has no netem). Made and removed by whoever uses them; root."""

from __future__ import annotations

import os
import shutil
import subprocess

# DDS between the hosts: UDP only (shared memory would bypass the network), discovery on the subnet
DDS_ENV = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
CLONE_NEWNET = 0x40000000


def host_env(env: dict[str, str]) -> dict[str, str]:
    """`env` for a process on one of the hosts: DDS_ENV, without a Fast DDS profile (the launch's loopback
    profile would keep it off the hosts' network) or the deprecated ROS_LOCALHOST_ONLY."""
    out = {k: v for k, v in env.items() if k not in ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE",
                                                     "ROS_LOCALHOST_ONLY")}  # fmt: skip
    return {**out, **DDS_ENV}


def unavailable() -> str | None:
    """Why namespaces cannot be used here, or None."""
    if os.geteuid() != 0:
        return f"network namespaces need root (CAP_NET_ADMIN); this process runs as uid {os.geteuid()}"
    for tool in ("ip", "iptables"):
        if shutil.which(tool) is None:
            return f"{tool} is not installed (Debian packages iproute2, iptables: tools/system_deps.sh)"
    probe = f"spfp_probe_{os.getpid()}"
    r = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if r.returncode != 0:
        return f"ip netns add failed: {r.stderr.strip()}"
    try:
        r = subprocess.run(
            ["ip", "netns", "exec", probe, "iptables", "-A", "INPUT", "-m", "statistic", "--mode", "random",
             "--probability", "0.5", "-j", "DROP"], capture_output=True, text=True,
        )  # fmt: skip
        if r.returncode != 0:
            return f"iptables' statistic match does not work in a namespace: {r.stderr.strip()}"
    finally:
        subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return None


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True)


class HostNetwork:
    """`hosts` namespaces on 10.77.0.0/24 behind one bridge; names carry the pid (parallel runs)."""

    def __init__(self, hosts: list[str]) -> None:
        tag = os.getpid() % 100000
        self.switch = f"spfp{tag}_sw"
        self.ns = {h: f"spfp{tag}_{h}" for h in hosts}
        self.addr = {h: f"10.77.0.{i + 1}" for i, h in enumerate(hosts)}

    def __enter__(self) -> HostNetwork:
        try:
            _ip("netns", "add", self.switch)
            _ip("-n", self.switch, "link", "add", "br0", "type", "bridge")
            _ip("-n", self.switch, "link", "set", "br0", "up")
            for i, (h, ns) in enumerate(self.ns.items()):
                _ip("netns", "add", ns)
                port = f"p{i}"
                _ip("-n", self.switch, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", ns)
                _ip("-n", self.switch, "link", "set", port, "master", "br0")
                _ip("-n", self.switch, "link", "set", port, "up")
                _ip("-n", ns, "addr", "add", f"{self.addr[h]}/24", "dev", "eth0")
                _ip("-n", ns, "link", "set", "eth0", "up")
                _ip("-n", ns, "link", "set", "lo", "up")
                _ip("-n", ns, "route", "add", "224.0.0.0/4", "dev", "eth0")  # DDS discovery (multicast)
        except BaseException:
            self.__exit__()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        for ns in [*self.ns.values(), self.switch]:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)

    def drop_input(self, host: str, probability: float) -> None:
        """Drop each packet arriving at `host` with this probability."""
        if probability <= 0:
            return
        subprocess.run(
            ["ip", "netns", "exec", self.ns[host], "iptables", "-A", "INPUT", "-i", "eth0", "-m", "statistic",
             "--mode", "random", "--probability", f"{probability:g}", "-j", "DROP"], check=True,
        )  # fmt: skip

    def dropped(self, host: str) -> int:
        """Packets the loss rule of `host` has dropped so far."""
        out = subprocess.run(
            ["ip", "netns", "exec", self.ns[host], "iptables", "-L", "INPUT", "-v", "-n", "-x"],
            check=True, capture_output=True, text=True,
        ).stdout  # fmt: skip
        return sum(int(line.split()[0]) for line in out.splitlines() if "DROP" in line and "statistic" in line)

    def command(self, host: str, argv: list[str]) -> list[str]:
        """`argv` run on `host`."""
        return ["ip", "netns", "exec", self.ns[host], *argv]

    def join(self, host: str) -> None:
        """This process's thread, and the threads it starts from now on, on `host` (setns(2)): a DDS
        participant made afterwards talks on the hosts' network."""
        import ctypes

        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        with open(f"/var/run/netns/{self.ns[host]}") as f:
            if libc.setns(f.fileno(), CLONE_NEWNET) != 0:
                err = ctypes.get_errno()
                raise OSError(err, f"setns to {host}: {os.strerror(err)}")
