"""Where the DDS traffic of a run may go: this host only (the default), or every network.

``host`` (the default of ``uvms run``, the tests, the Makefile and the bench scripts): Fast DDS
loads ``config/dds/host_only.xml`` as its default participant profile
(FASTRTPS_DEFAULT_PROFILES_FILE, read by the Fast DDS 2.14 of the ROS wheels; Fast DDS 3 reads
FASTDDS_DEFAULT_PROFILES_FILE and another XML): shared memory plus UDPv4 on 127.0.0.1, no
multicast, discovery by unicast to 127.0.0.1 only. Nothing is bound to 0.0.0.0 or to an external
address, so a participant on another machine or in another network namespace neither sees the run
nor reaches it. ROS_AUTOMATIC_DISCOVERY_RANGE is set to SUBNET there on purpose: with LOCALHOST,
rmw_fastrtps adds transports of its own to the profile's, and those bind 0.0.0.0 and the
external interface (seen with /proc/<pid>/net/udp); the profile already confines discovery.

``external`` (``uvms run --network external``, for a graph spread over two computers): no profile
of ours, Fast DDS's builtin transports, ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET; a profile file the
user set (FASTRTPS_DEFAULT_PROFILES_FILE) is kept.

A tether (planner topside, controller beside the vehicle's drivers): :func:`tether_profile` fills
``config/dds/tether.xml.in`` for one interface and the other computer's addresses (UDPv4 on lo
and that interface only, unicast discovery to those peers, no multicast, no shared memory), and
:func:`apply_tether` sets the environment that loads it (the ``external`` network with that
profile). ``uvms tether --interface IF --peer ADDRESS --out FILE``
writes the file and prints the shell lines, for nodes started by hand on each computer.

Every process that creates a ROS context must have this environment before its first rclpy.init:
child processes get it through :func:`apply` on their environment, the current process through
``apply(os.environ)`` before it imports rclpy's middleware.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import MutableMapping, Sequence
from ipaddress import IPv4Address
from pathlib import Path
from string import Template
from typing import Final

from uvms_model.paths import config_dir

HOST: Final = "host"
EXTERNAL: Final = "external"
NETWORKS: Final = (HOST, EXTERNAL)

NETWORK_VARIABLE: Final = "UVMS_NETWORK"  # the choice of `uvms run --network`, for its children
PROFILES_VARIABLE: Final = "FASTRTPS_DEFAULT_PROFILES_FILE"  # Fast DDS 2.x
DISCOVERY_RANGE_VARIABLE: Final = "ROS_AUTOMATIC_DISCOVERY_RANGE"
# Read by rmw_fastrtps beside a profile: unset for a tether (its peers are in the profile).
LEAKED_VARIABLES: Final = ("ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS")
PEER_LOCATOR: Final = (
    "            <locator>\n"
    "              <udpv4>\n"
    "                <address>{}</address>\n"
    "              </udpv4>\n"
    "            </locator>"
)


class NetworkError(ValueError):
    """An unknown network choice, or the profile file is missing."""


def host_only_profile() -> Path:
    """The Fast DDS profile file of the ``host`` network (config/dds/host_only.xml)."""
    return config_dir() / "dds" / "host_only.xml"


def network_of(env: MutableMapping[str, str]) -> str:
    """The network chosen in ``env`` (UVMS_NETWORK), ``host`` when unset."""
    network = env.get(NETWORK_VARIABLE) or HOST
    if network not in NETWORKS:
        raise NetworkError(f"{NETWORK_VARIABLE}={network}: expected one of {', '.join(NETWORKS)}")
    return network


def apply(env: MutableMapping[str, str], network: str | None = None) -> str:
    """Set the DDS transport variables of ``network`` (default: ``network_of(env)``) in ``env``.

    Returns the network applied; it is also written to UVMS_NETWORK, so processes started with
    ``env`` apply the same one.
    """
    network = network_of(env) if network is None else network
    if network not in NETWORKS:
        raise NetworkError(f"network {network}: expected one of {', '.join(NETWORKS)}")
    env[NETWORK_VARIABLE] = network
    env[DISCOVERY_RANGE_VARIABLE] = "SUBNET"
    profile = host_only_profile()
    if network == HOST:
        if not profile.is_file():
            raise NetworkError(f"the host-only DDS profile {profile} is missing")
        env[PROFILES_VARIABLE] = str(profile)
    elif env.get(PROFILES_VARIABLE) == str(profile):  # inherited from a host-only parent
        del env[PROFILES_VARIABLE]
    return network


def tether_template() -> Path:
    """The Fast DDS profile template of a tether (config/dds/tether.xml.in)."""
    return config_dir() / "dds" / "tether.xml.in"


def tether_profile(interface: str, peers: Sequence[str]) -> str:
    """The Fast DDS profile (XML text) of a tether on ``interface`` to the computer at ``peers``.

    ``interface`` is a network interface's name (``eth1``, at most 15 characters); ``peers`` are
    the other computer's IPv4 addresses on the tether (one at least). 127.0.0.1 is added to the
    initial peers, for the participants of this computer.
    """
    if not interface or len(interface) > 15 or any(c in interface for c in "<>&\"'/ "):
        raise NetworkError(f"tether interface {interface!r}: expected a network interface name")
    if not peers:
        raise NetworkError("tether: give the other computer's address (--peer)")
    addresses = []
    for peer in peers:
        try:
            addresses.append(str(IPv4Address(peer)))
        except ValueError:
            raise NetworkError(f"tether peer {peer!r}: expected an IPv4 address") from None
    locators = "\n".join(PEER_LOCATOR.format(a) for a in ("127.0.0.1", *addresses))
    return Template(tether_template().read_text()).substitute(interface=interface, peers=locators)


def apply_tether(env: MutableMapping[str, str], profile: Path) -> None:
    """Set in ``env`` the variables that load the tether profile file ``profile``."""
    for leaked in LEAKED_VARIABLES:
        env.pop(leaked, None)
    env[PROFILES_VARIABLE] = str(profile)
    apply(env, EXTERNAL)  # keeps the user's profile; ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET


TETHER_HELP: Final = (
    "DDS settings of the nodes on a tether (two computers): write the Fast DDS profile of one "
    "computer's side and print the shell lines that load it (eval them, or put them in the "
    "nodes' environment). Run it on each computer with its own interface and the other "
    "computer's address. Both sides also need the same ROS_DOMAIN_ID."
)


def add_tether_arguments(tether: argparse.ArgumentParser) -> None:
    """The options of ``uvms tether`` (uvms_bringup.cli)."""
    tether.add_argument("--interface", required=True, help="this computer's tether interface")
    tether.add_argument(
        "--peer",
        required=True,
        action="append",
        metavar="ADDRESS",
        help="the other computer's IPv4 address on the tether (repeatable)",
    )
    tether.add_argument("--out", required=True, type=Path, help="the profile file to write")


def write_tether(interface: str, peers: Sequence[str], out: Path) -> int:
    """``uvms tether``: write the profile to ``out``, print the environment lines; 0, or 2 with
    one line on stderr (a bad interface or peer, a file that cannot be written)."""
    try:
        out.write_text(tether_profile(interface, peers))
    except (NetworkError, OSError) as error:
        print(f"uvms tether: {error}", file=sys.stderr)
        return 2
    env: dict[str, str] = {}
    apply_tether(env, out.resolve())
    print(f"unset {' '.join(LEAKED_VARIABLES)}")
    for name in (PROFILES_VARIABLE, DISCOVERY_RANGE_VARIABLE, NETWORK_VARIABLE):
        print(f"export {name}={env[name]}")
    return 0
