"""DDS isolation (uvms_bringup.isolation): what a node of a run binds, who can discover it.

The environment under test is the runner's own (uvms_bringup.runner.graph_environment), with
``UVMS_NETWORK`` host (the default) or external. Each case has its control: the external network
binds 0.0.0.0 and the external interface, and is discovered from another network namespace, so
the assertions on the host network can fail.

Two computers on a tether are two network namespaces joined by a veth pair, each side with its
tether profile (isolation.tether_profile); a third namespace hangs off the first one's other
interface, as an office network would. These tests need root (``ip netns``) and skip without it.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from ipaddress import ip_address
from pathlib import Path

import pytest

from uvms_analysis.bag import read_messages
from uvms_bringup import cli, isolation, runner
from uvms_bringup.domains import DomainLease, graph_environment

# A node that publishes a string 10 times a second; "ready" once its participant is up.
PUBLISHER = """
import rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("isolation_publisher")
publisher = node.create_publisher(String, "/isolation_test", 10)
node.create_timer(0.1, lambda: publisher.publish(String(data="hello")))
print("ready", flush=True)
rclpy.spin(node)
"""

# A participant that waits up to argv[1] s for a publisher of /isolation_test or a message.
LISTENER = """
import sys, time
import rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("isolation_listener")
received = []
node.create_subscription(String, "/isolation_test", received.append, 10)
deadline = time.monotonic() + float(sys.argv[1])
while time.monotonic() < deadline and not received:
    rclpy.spin_once(node, timeout_sec=0.1)
print(f"publishers {node.count_publishers('/isolation_test')} received {len(received)}")
"""

LISTEN_S = 8.0  # how long the participant in the other namespace tries [s]


def udp_sockets(pid: int) -> list[tuple[str, int]]:
    """(local address, port) of every UDP socket the process holds (/proc/<pid>/fd, net/udp*)."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        with contextlib.suppress(OSError):
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
            if link.startswith("socket:["):
                inodes.add(link[len("socket:[") : -1])
    found = []
    for table, family in (("udp", socket.AF_INET), ("udp6", socket.AF_INET6)):
        for line in Path(f"/proc/{pid}/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            if fields[9] not in inodes:
                continue
            address_hex, port_hex = fields[1].split(":")
            raw = bytes.fromhex(address_hex)  # 32-bit words in host (little-endian) order
            raw = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
            found.append((socket.inet_ntop(family, raw), int(port_hex, 16)))
    return sorted(found)


def off_host(sockets: list[tuple[str, int]]) -> list[tuple[str, int]]:
    """The sockets bound to a wildcard or a non-loopback address."""
    return [(address, port) for address, port in sockets if not ip_address(address).is_loopback]


@contextlib.contextmanager
def publisher_process(
    env: dict[str, str], namespace: str | None = None
) -> Iterator[subprocess.Popen[str]]:
    """The PUBLISHER node (in ``namespace``), running (its participant up) until the block ends."""
    process = subprocess.Popen(
        [*in_namespace(namespace), sys.executable, "-c", PUBLISHER],
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert process.stdout is not None
        line = process.stdout.readline()  # blocks until "ready" or the process ended
        assert line.strip() == "ready", line + process.stdout.read()
        yield process
    finally:
        process.kill()
        process.wait(10)


def in_namespace(namespace: str | None) -> list[str]:
    """The command prefix that runs a program in the network namespace (none: here)."""
    return [] if namespace is None else ["ip", "netns", "exec", namespace]


def run_environment(network: str, tmp_path: Path, domain_id: int) -> dict[str, str]:
    """The nodes' environment of a run on ``network`` (as `uvms run --network <network>`)."""
    os.environ[isolation.NETWORK_VARIABLE] = network
    try:
        return graph_environment(domain_id, tmp_path / network)
    finally:
        isolation.apply(os.environ, isolation.HOST)  # this test process stays isolated


def bound_sockets(env: dict[str, str]) -> list[tuple[str, int]]:
    """The UDP sockets of a node started with ``env``, once its participant is up."""
    with publisher_process(env) as process:
        return udp_sockets(process.pid)


@pytest.mark.parametrize("seeds", [(), ("--seeds", "1")], ids=["cases", "seeds"])
@pytest.mark.parametrize("network", isolation.NETWORKS)
def test_uvms_run_network_reaches_the_environment_the_runner_starts_its_nodes_with(
    tmp_path, monkeypatch, network, seeds
):
    """`uvms run --network ...` (and with --seeds) from the command line to the environment of
    the nodes (runner._Run.env): no node is started, no DDS participant made (a run on the
    external network would bind the external interfaces)."""
    envs = []

    def execute(run):
        envs.append(dict(run.env))
        return runner.RunOutcome(run.spec.case, run.spec.run_dir, error="stopped by the test")

    monkeypatch.setattr(runner._Run, "execute", execute)
    monkeypatch.setenv(isolation.NETWORK_VARIABLE, isolation.HOST)  # restored after the test
    args = ["run", "--scenario", "paper_arc", "--case", "proposed_c1", "--network", network]
    code = cli.main([*args, "--out", str(tmp_path / "out"), *seeds])
    assert code == runner.EXIT_FAILED  # the stand-in's error
    (env,) = envs
    assert env[isolation.NETWORK_VARIABLE] == network
    assert env[isolation.DISCOVERY_RANGE_VARIABLE] == "SUBNET"
    # this test process runs on the host profile (test/conftest.py): external must drop it
    assert os.environ[isolation.PROFILES_VARIABLE] == str(isolation.host_only_profile())
    profile = env.get(isolation.PROFILES_VARIABLE)
    if network == isolation.HOST:
        assert profile == str(isolation.host_only_profile())
    else:
        assert profile is None


def test_a_node_on_the_host_network_binds_loopback_only(tmp_path):
    with DomainLease() as domain_id:
        isolated = bound_sockets(run_environment(isolation.HOST, tmp_path, domain_id))
        external = bound_sockets(run_environment(isolation.EXTERNAL, tmp_path, domain_id))
    print(f"host network: {isolated}\nexternal network: {external}")
    assert isolated, "the node bound no UDP socket at all"
    assert off_host(isolated) == []
    assert off_host(external), "the control: Fast DDS's defaults bind beyond loopback"


# --- a participant in another network namespace -------------------------------------------------

NAMESPACE = f"uvms_iso_{os.getpid()}"
HOST_LINK, NAMESPACE_LINK = f"uvh{os.getpid()}", f"uvn{os.getpid()}"
# A link-local pair on a veth link inside this machine: the namespace reaches the host's
# interfaces as a second computer on the same network would, and nothing else.
_SUBNET = f"169.254.{1 + os.getpid() % 250}"  # one per test session
HOST_ADDRESS, NAMESPACE_ADDRESS = f"{_SUBNET}.1/30", f"{_SUBNET}.2/30"


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True, timeout=30)


def _add_namespace(name: str) -> None:
    """``ip netns add name``, or skip the test with the reason when that is not permitted."""
    try:
        _ip("netns", "add", name)
    except (OSError, subprocess.CalledProcessError) as error:
        reason = (getattr(error, "stderr", "") or str(error)).strip()
        pytest.skip(f"cannot create a network namespace (needs root and iproute2): {reason}")


@pytest.fixture(scope="module")
def other_namespace() -> Iterator[str]:
    """A network namespace joined to this host by a veth link; removed at the end."""
    _add_namespace(NAMESPACE)
    try:
        _ip("link", "add", HOST_LINK, "type", "veth", "peer", "name", NAMESPACE_LINK)
        _ip("link", "set", NAMESPACE_LINK, "netns", NAMESPACE)
        _ip("addr", "add", HOST_ADDRESS, "dev", HOST_LINK)
        _ip("link", "set", HOST_LINK, "up")
        inside = ("netns", "exec", NAMESPACE, "ip")
        _ip(*inside, "addr", "add", NAMESPACE_ADDRESS, "dev", NAMESPACE_LINK)
        _ip(*inside, "link", "set", NAMESPACE_LINK, "up")
        _ip(*inside, "link", "set", "lo", "up")
        _ip(*inside, "route", "add", "default", "via", HOST_ADDRESS.split("/")[0])
        yield NAMESPACE
    finally:
        with contextlib.suppress(subprocess.CalledProcessError):
            _ip("link", "del", HOST_LINK)  # both ends of the pair
        _ip("netns", "del", NAMESPACE)


def heard_from_namespace(namespace: str, env: dict[str, str]) -> str:
    """What the LISTENER in ``namespace`` (same domain; Fast DDS defaults, or the profile file
    of ``env`` if not the host-only one) saw of a publisher."""
    listener_env = dict(env)
    isolation.apply(listener_env, isolation.EXTERNAL)  # the intruder uses no profile of ours
    result = subprocess.run(
        ["ip", "netns", "exec", namespace, sys.executable, "-c", LISTENER, str(LISTEN_S)],
        env=listener_env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout.strip().splitlines()[-1]


def test_a_participant_in_another_network_namespace_does_not_discover_the_run(
    tmp_path, other_namespace
):
    with DomainLease() as domain_id:
        outcome = {}
        for network in (isolation.EXTERNAL, isolation.HOST):
            env = run_environment(network, tmp_path, domain_id)
            with publisher_process(env):
                started = time.monotonic()
                outcome[network] = heard_from_namespace(other_namespace, env)
                print(f"{network}: {outcome[network]} ({time.monotonic() - started:.1f} s)")
    assert outcome[isolation.EXTERNAL] != "publishers 0 received 0", "the control failed"
    assert outcome[isolation.HOST] == "publishers 0 received 0"


# --- two computers on a tether ------------------------------------------------------------------

_PID = os.getpid()
_OCTET = 1 + _PID % 250  # private addresses, one /30 per link, one set per test session
TOPSIDE, VEHICLE, OFFICE = f"uvms_ta_{_PID}", f"uvms_tb_{_PID}", f"uvms_tc_{_PID}"
TOPSIDE_LINK, VEHICLE_LINK = f"uvta{_PID}", f"uvtb{_PID}"  # the tether
TOPSIDE_OFFICE_LINK, OFFICE_LINK = f"uvoa{_PID}", f"uvoc{_PID}"  # the topside's other network
TOPSIDE_ADDRESS, VEHICLE_ADDRESS = f"10.213.{_OCTET}.1", f"10.213.{_OCTET}.2"
TOPSIDE_OFFICE_ADDRESS, OFFICE_ADDRESS = f"10.213.{_OCTET}.5", f"10.213.{_OCTET}.6"


def _link(a: tuple[str, str, str], b: tuple[str, str, str]) -> None:
    """A veth pair between two namespaces: (namespace, link name, address) of each end."""
    _ip("link", "add", a[1], "type", "veth", "peer", "name", b[1])
    for namespace, link, address in (a, b):
        _ip("link", "set", link, "netns", namespace)
        _ip("-n", namespace, "addr", "add", f"{address}/30", "dev", link)
        _ip("-n", namespace, "link", "set", link, "up")


@pytest.fixture(scope="module")
def tether(tmp_path_factory) -> Iterator[dict[str, Path]]:
    """Topside and vehicle namespaces on a veth tether, an office namespace off the topside's
    second interface; the tether profile file of each side. All removed at the end."""
    created = []
    try:
        for namespace in (TOPSIDE, VEHICLE, OFFICE):
            _add_namespace(namespace)
            created.append(namespace)
            _ip("-n", namespace, "link", "set", "lo", "up")
        _link((TOPSIDE, TOPSIDE_LINK, TOPSIDE_ADDRESS), (VEHICLE, VEHICLE_LINK, VEHICLE_ADDRESS))
        _link(
            (TOPSIDE, TOPSIDE_OFFICE_LINK, TOPSIDE_OFFICE_ADDRESS),
            (OFFICE, OFFICE_LINK, OFFICE_ADDRESS),
        )
        _ip("-n", OFFICE, "route", "add", "default", "via", TOPSIDE_OFFICE_ADDRESS)
        folder = tmp_path_factory.mktemp("tether")
        profiles = {TOPSIDE: folder / "topside.xml", VEHICLE: folder / "vehicle.xml"}
        for namespace, interface, peer in (
            (TOPSIDE, TOPSIDE_LINK, VEHICLE_ADDRESS),
            (VEHICLE, VEHICLE_LINK, TOPSIDE_ADDRESS),
        ):
            profiles[namespace].write_text(isolation.tether_profile(interface, [peer]))
        yield profiles
    finally:
        for namespace in created:  # deleting a namespace deletes the veth ends in it
            with contextlib.suppress(subprocess.CalledProcessError):
                _ip("netns", "del", namespace)


def tether_environment(env: dict[str, str], profile: Path) -> dict[str, str]:
    """``env`` with the tether profile ``profile`` applied."""
    env = dict(env)
    isolation.apply_tether(env, profile)
    return env


def test_the_tether_profile_binds_lo_and_the_tether_only_and_the_other_side_hears(
    tmp_path, tether
):
    """The topside's publisher with its tether profile binds 127.0.0.1 and its tether address
    only, is heard on the vehicle side, not from the office network; the control: with Fast
    DDS's defaults the office hears it."""
    with DomainLease() as domain_id:
        external = run_environment(isolation.EXTERNAL, tmp_path, domain_id)
        topside = tether_environment(external, tether[TOPSIDE])
        vehicle = tether_environment(external, tether[VEHICLE])
        with publisher_process(topside, TOPSIDE) as process:
            sockets = udp_sockets(process.pid)
            heard = {
                VEHICLE: heard_from_namespace(VEHICLE, vehicle),
                OFFICE: heard_from_namespace(OFFICE, external),
            }
        with publisher_process(external, TOPSIDE):
            control = heard_from_namespace(OFFICE, external)
    print(f"sockets {sockets}\nheard {heard}\ncontrol (defaults) {control}")
    assert {address for address, _ in sockets} == {"127.0.0.1", TOPSIDE_ADDRESS}
    publishers, received = heard[VEHICLE].split()[1::2]
    assert publishers == "1" and int(received) >= 1, heard[VEHICLE]
    assert heard[OFFICE] == "publishers 0 received 0"
    assert control != "publishers 0 received 0", "the control failed"


# The double rig (uvms_bringup.double_rig) in the vehicle namespace, spec from argv[1] (JSON).
RIG = """
import json, sys
from pathlib import Path
from uvms_bringup.double_rig import RigSpec, run_against_double
spec = json.loads(sys.argv[1])
result = run_against_double(RigSpec(**{**spec, "out": Path(spec["out"])}))
print(json.dumps({"metrics": result.metrics, "controller": result.controller_status}))
"""
RIG_WALL_S = 600.0  # start-up, the double's duration and the shutdown, on a loaded machine [s]
# Input timeouts [s] of both nodes: this test is about the link, and a loaded machine starves the
# double (3123 overruns of 4000 ticks once at load 13: a 3.4 s hole in the planner's references
# with the defaults of 0.1-0.2 s).
TOLERANT = {"odometry_timeout_s": 0.5, "joint_states_timeout_s": 0.5}
LINKED = 100  # at least this many periods of control (1 s of paper_arc), none without the tether


def test_the_planner_topside_drives_the_controller_on_the_vehicle_over_the_tether(
    tmp_path, tether
):
    """Planner (real time) in the topside namespace; controller, recorder and bridge double in
    the vehicle namespace: the recorder beside the controller records the planner's references
    and the controller's commands, which answer them (not the failsafe)."""
    spec = {
        "out": str(tmp_path / "run"),
        "duration_s": 8.0,
        "double_options": ["--odometry-rate-hz", "50", "--joint-states-rate-hz", "100"],
        "planner": TOLERANT,
        "controller": {**TOLERANT, "reference_timeout_s": 0.5},
        "wrappers": {"planner": in_namespace(TOPSIDE)},
        "environments": {"planner": {isolation.PROFILES_VARIABLE: str(tether[TOPSIDE])}},
    }
    env = tether_environment(dict(os.environ), tether[VEHICLE])
    env.pop("ROS_DOMAIN_ID", None)  # the rig leases one
    result = subprocess.run(
        [*in_namespace(VEHICLE), sys.executable, "-c", RIG, json.dumps(spec)],
        env=env,
        capture_output=True,
        text=True,
        timeout=RIG_WALL_S,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    report = json.loads(result.stdout.strip().splitlines()[-1])
    print(report)
    by_topic = read_messages(tmp_path / "run" / "bag").by_topic
    references = by_topic.get("planner/vehicle_reference", [])
    assert len(references) >= LINKED, "the planner's references did not cross the tether"
    wrenches = [m.wrench for _, m in by_topic.get("controller/wrench", [])]
    driven = [w for w in wrenches if any((w.force.x, w.force.y, w.force.z, w.torque.z))]
    assert len(driven) >= LINKED, f"{len(driven)} of {len(wrenches)} commands are not the failsafe"
    assert report["metrics"]["non_finite_commands"] == 0
    assert report["metrics"]["answered_rate"] >= 0.9
    assert int(report["controller"].get("rejected_messages", "0")) == 0
