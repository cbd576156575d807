"""The tether profile of uvms_bringup.isolation (two computers: test/graph/test_isolation.py)."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from uvms_bringup import isolation

NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"


def test_the_profile_allows_lo_and_the_interface_and_peers_loopback_and_the_other_side():
    root = ET.fromstring(isolation.tether_profile("eth1", ["192.168.2.2", "10.0.0.7"]))
    allowed = [e.get("name") for e in root.iter(f"{NS}interface")]
    peers = [a.text for a in next(root.iter(f"{NS}initialPeersList")).iter(f"{NS}address")]
    assert allowed == ["lo", "eth1"]
    assert peers == ["127.0.0.1", "192.168.2.2", "10.0.0.7"]
    assert [e.text for e in root.iter(f"{NS}type")] == ["UDPv4"]  # no shared memory
    assert next(root.iter(f"{NS}useBuiltinTransports")).text == "false"


@pytest.mark.parametrize(
    ("interface", "peers", "message"),
    [
        ("eth1", ["192.168.2"], "tether peer '192.168.2': expected an IPv4 address"),
        ("eth1", [], "give the other computer's address"),
        ('eth1"/>', ["192.168.2.2"], "expected a network interface name"),
        ("a_name_of_16_chr", ["192.168.2.2"], "expected a network interface name"),
    ],
)
def test_a_bad_interface_or_peer_is_refused_with_the_reason(interface, peers, message):
    with pytest.raises(isolation.NetworkError, match=message):
        isolation.tether_profile(interface, peers)


def test_the_command_writes_the_profile_and_prints_the_environment(tmp_path):
    out = tmp_path / "tether.xml"
    command = [sys.executable, "-m", "uvms_bringup.isolation", "tether"]
    result = subprocess.run(
        [*command, "--interface", "eth1", "--peer", "192.168.2.2", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert out.read_text() == isolation.tether_profile("eth1", ["192.168.2.2"])
    assert result.stdout.splitlines() == [
        "unset ROS_LOCALHOST_ONLY ROS_STATIC_PEERS",
        f"export FASTRTPS_DEFAULT_PROFILES_FILE={out.resolve()}",
        "export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET",
        "export UVMS_NETWORK=external",
    ]
    bad = subprocess.run(
        [*command, "--interface", "eth1", "--peer", "nope", "--out", str(tmp_path / "x.xml")],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.strip().splitlines() == [
        "python -m uvms_bringup.isolation tether: tether peer 'nope': expected an IPv4 address"
    ]
