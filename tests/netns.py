"""Network namespaces as test hosts, joined by veth pairs and a bridge, with nothing outside.

``TestNetwork(roles)`` makes one namespace per role (``<tag>-plant``, ``<tag>-sas``, ...) and a
switch namespace (``<tag>-switch``) holding the bridge ``br0``. Each host has one interface,
``eth0``, the end of a veth pair whose other end (named after the role) is a port of the
bridge. Addresses come from 198.18.0.0/24 (RFC 2544, reserved for network testing) and exist
only on the hosts' ``eth0``; ``lo`` is up in every namespace; no namespace has a default route
or any route beyond the /24, IPv6 is off, and the root namespace is not touched. Everything is
removed by ``delete`` (``ip netns del`` takes the veth pairs and the bridge with it), after the
processes still inside the namespaces (only ones this test started) are killed.

Faults: ``set_loss(percent)`` drops that share of every host's outgoing packets on ``eth0``
(nftables: ``oifname != lo numgen random mod 100 < P drop``, counted: ``dropped``), so each
packet crossing a link is lost with probability P once; ``cut(role)`` / ``restore(role)`` set
the role's bridge port down / up (``ip link set ... down``), as if its cable were pulled at the
switch.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import time
import uuid
from collections.abc import Iterator, Sequence

#: The /24 the hosts' addresses are taken from (reserved for network testing, RFC 2544).
SUBNET_PREFIX = "198.18.0."
SUBNET_BITS = 24
#: nftables table of the loss rule, in each host namespace.
LOSS_TABLE = "fsw_loss"
#: nftables table of the multicast block, in each host namespace.
MULTICAST_TABLE = "fsw_no_multicast"


def _run(argv: Sequence[str], timeout: float = 10.0) -> subprocess.CompletedProcess:
    """Run a command; raise RuntimeError with its stderr when it fails."""
    done = subprocess.run(list(argv), capture_output=True, text=True, timeout=timeout)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)}: {done.stderr.strip() or done.returncode}")
    return done


def namespaces_unavailable() -> str | None:
    """Why network namespaces with a veth pair and a bridge cannot be made here (None: they
    can): not root, no ``ip`` command, or the kernel or container refuses."""
    if os.geteuid() != 0:
        return "network namespaces need root"
    if shutil.which("ip") is None:
        return "no ip command (iproute2)"
    name = f"fswcheck-{uuid.uuid4().hex[:8]}"
    try:
        _run(["ip", "netns", "add", name])
    except (RuntimeError, subprocess.TimeoutExpired) as err:
        return f"cannot create a network namespace: {err}"
    try:
        _run(["ip", "-n", name, "link", "add", "name", "br0", "type", "bridge"])
        _run(["ip", "-n", name, "link", "add", "name", "a", "type", "veth", "peer", "name",
                  "b"])
    except (RuntimeError, subprocess.TimeoutExpired) as err:
        return f"cannot create a bridge and a veth pair in a namespace: {err}"
    finally:
        subprocess.run(["ip", "netns", "del", name], capture_output=True, timeout=10.0)
    return None


def nftables_unavailable() -> str | None:
    """Why the loss rule cannot be installed (None: it can): no ``nft`` command."""
    if shutil.which("nft") is None:
        return "no nft command (install nftables: apt-get install -y nftables)"
    return None


@contextlib.contextmanager
def made_network(roles: Sequence[str], tag: str | None = None) -> Iterator[TestNetwork]:
    """A ``TestNetwork`` of ``roles`` created for the block and deleted afterwards, whatever
    happened; then asserts that none of its namespaces is left behind."""
    net = TestNetwork(roles, tag=tag)
    try:
        net.create()
        yield net
    finally:
        net.delete()
    assert not net.existing(), f"namespaces left behind: {net.existing()}"


class TestNetwork:
    """Namespaced test hosts on one bridge; see the module docstring. ``create`` builds them,
    ``delete`` removes everything (safe to call after a partial ``create``)."""

    __test__ = False  # not a pytest test class

    def __init__(self, roles: Sequence[str], tag: str | None = None) -> None:
        if len(roles) > 250:
            raise ValueError("at most 250 hosts on the /24")
        self.tag = tag or f"fsw{os.getpid()}"
        self.roles = tuple(roles)
        self.switch = f"{self.tag}-switch"
        self.namespaces = {role: f"{self.tag}-{role}" for role in self.roles}
        self.addresses = {role: f"{SUBNET_PREFIX}{i + 1}" for i, role in enumerate(self.roles)}
        self._made: list[str] = []

    # -- life cycle ------------------------------------------------------------------------
    def create(self) -> None:
        """Make the switch and host namespaces, the bridge, the veth pairs and addresses."""
        sw = self.switch
        self._add_namespace(sw)
        _run(["ip", "-n", sw, "link", "add", "name", "br0", "type", "bridge", "mcast_snooping",
              "0"])
        _run(["ip", "-n", sw, "link", "set", "br0", "up"])
        for role, ns in self.namespaces.items():
            self._add_namespace(ns)
            _run(["ip", "-n", sw, "link", "add", "name", role, "type", "veth", "peer", "name",
                  "eth0", "netns", ns])
            _run(["ip", "-n", sw, "link", "set", role, "master", "br0"])
            _run(["ip", "-n", sw, "link", "set", role, "up"])
            _run(["ip", "-n", ns, "addr", "add", f"{self.addresses[role]}/{SUBNET_BITS}",
                  "dev", "eth0"])
            _run(["ip", "-n", ns, "link", "set", "eth0", "up"])

    def _add_namespace(self, ns: str) -> None:
        _run(["ip", "netns", "add", ns])
        self._made.append(ns)
        _run(["ip", "-n", ns, "link", "set", "lo", "up"])
        for key in ("all", "default"):
            subprocess.run(["ip", "netns", "exec", ns, "sysctl", "-q", "-w",
                            f"net.ipv6.conf.{key}.disable_ipv6=1"], capture_output=True,
                           timeout=10.0)

    def delete(self) -> None:
        """Kill what still runs inside the namespaces, then delete them (bridge and veth
        pairs go with them)."""
        for ns in reversed(self._made):
            self._kill_inside(ns)
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=10.0)
        self._made.clear()

    @staticmethod
    def _kill_inside(ns: str) -> None:
        listed = subprocess.run(["ip", "netns", "pids", ns], capture_output=True, text=True,
                                timeout=10.0)
        pids = [int(p) for p in listed.stdout.split()]
        for pid in pids:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 5.0
        while pids and time.monotonic() < deadline:
            pids = [p for p in pids if os.path.exists(f"/proc/{p}")]
            time.sleep(0.01)

    def existing(self) -> list[str]:
        """The namespaces of this network that exist now (empty after ``delete``)."""
        listed = _run(["ip", "netns", "list"]).stdout.split("\n")
        names = {line.split()[0] for line in listed if line.strip()}
        return [ns for ns in (self.switch, *self.namespaces.values()) if ns in names]

    # -- use -------------------------------------------------------------------------------
    def argv(self, role: str, argv: Sequence[str]) -> list[str]:
        """``argv`` run on the host ``role`` (``ip netns exec``)."""
        return ["ip", "netns", "exec", self.namespaces[role], *argv]

    def set_loss(self, percent: int) -> None:
        """Drop ``percent`` % of every host's outgoing packets on its link (0: none)."""
        if not 0 <= percent <= 100:
            raise ValueError(f"loss must be 0..100 %, got {percent}")
        self._drop_rule(LOSS_TABLE, f"numgen random mod 100 < {percent}" if percent else "")

    def block_multicast(self, block: bool) -> None:
        """Drop (or stop dropping) every multicast packet the hosts send on their links, as a
        network that filters multicast does: discovery then needs static peers."""
        self._drop_rule(MULTICAST_TABLE, "ip daddr 224.0.0.0/4" if block else "")

    def _drop_rule(self, table: str, match: str) -> None:
        """On every host, replace nftables ``table`` by one output rule that drops the packets
        matching ``match`` on the host's link ('': remove the table only)."""
        for ns in self.namespaces.values():
            subprocess.run(["ip", "netns", "exec", ns, "nft", "delete", "table", "inet",
                            table], capture_output=True, timeout=10.0)
            if not match:
                continue
            rules = (f"table inet {table} {{\n"
                     "  chain out {\n"
                     "    type filter hook output priority 0; policy accept;\n"
                     f"    oifname != \"lo\" {match} counter drop\n"
                     "  }\n"
                     "}\n")
            done = subprocess.run(["ip", "netns", "exec", ns, "nft", "-f", "-"], input=rules,
                                  capture_output=True, text=True, timeout=10.0)
            if done.returncode != 0:
                raise RuntimeError(f"nft in {ns}: {done.stderr.strip()}")

    def dropped(self, table: str = LOSS_TABLE) -> int:
        """Packets the loss rules (or, with ``MULTICAST_TABLE``, the multicast block) have
        dropped so far, all hosts (since they were set)."""
        total = 0
        for ns in self.namespaces.values():
            listed = subprocess.run(["ip", "netns", "exec", ns, "nft", "list", "table", "inet",
                                     table], capture_output=True, text=True, timeout=10.0)
            if listed.returncode != 0:
                continue
            words = listed.stdout.split()
            total += sum(int(words[i + 1]) for i, w in enumerate(words[:-1]) if w == "packets")
        return total

    def cut(self, role: str) -> None:
        """Set the bridge port of ``role`` down (its link is cut)."""
        _run(["ip", "-n", self.switch, "link", "set", role, "down"])

    def restore(self, role: str) -> None:
        """Set the bridge port of ``role`` up again."""
        _run(["ip", "-n", self.switch, "link", "set", role, "up"])

    def pin_neighbours(self) -> None:
        """Give every host permanent neighbour (ARP) entries for the others, so that a link
        that comes back up does not wait for address resolution."""
        macs = {}
        for role, ns in self.namespaces.items():
            shown = _run(["ip", "-n", ns, "link", "show", "eth0"]).stdout
            macs[role] = shown.split("link/ether ")[1].split()[0]
        for role, ns in self.namespaces.items():
            for other, address in self.addresses.items():
                if other != role:
                    _run(["ip", "-n", ns, "neigh", "replace", address, "lladdr", macs[other],
                          "dev", "eth0", "nud", "permanent"])

    def packets(self, role: str) -> tuple[int, int]:
        """(received, sent) packets on the host's ``eth0`` so far."""
        stats = _run(["ip", "-n", self.namespaces[role], "-s", "link", "show", "eth0"]).stdout
        lines = stats.splitlines()
        rx = next(i for i, line in enumerate(lines) if line.strip().startswith("RX:"))
        tx = next(i for i, line in enumerate(lines) if line.strip().startswith("TX:"))
        return int(lines[rx + 1].split()[1]), int(lines[tx + 1].split()[1])

    def routes(self, role: str) -> list[str]:
        """The IPv4 routes of the host ``role`` (all tables)."""
        out = _run(["ip", "-n", self.namespaces[role], "-4", "route", "show", "table", "all"])
        return [line for line in out.stdout.splitlines() if line.strip()]
