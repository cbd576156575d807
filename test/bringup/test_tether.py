"""The tether profile of uvms_bringup.isolation (two computers: test/graph/test_isolation.py)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from uvms_bringup import cli, isolation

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


def test_uvms_tether_writes_the_profile_and_prints_the_environment(tmp_path, capsys):
    out = tmp_path / "tether.xml"
    code = cli.main(["tether", "--interface", "eth1", "--peer", "192.168.2.2", "--out", str(out)])
    assert code == 0
    assert out.read_text() == isolation.tether_profile("eth1", ["192.168.2.2"])
    assert capsys.readouterr().out.splitlines() == [
        "unset ROS_LOCALHOST_ONLY ROS_STATIC_PEERS",
        f"export FASTRTPS_DEFAULT_PROFILES_FILE={out.resolve()}",
        "export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET",
        "export UVMS_NETWORK=external",
    ]
    bad = tmp_path / "x.xml"
    code = cli.main(["tether", "--interface", "eth1", "--peer", "nope", "--out", str(bad)])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == "" and not bad.exists()
    assert captured.err.strip().splitlines() == [
        "uvms tether: tether peer 'nope': expected an IPv4 address"
    ]
