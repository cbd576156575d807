"""DDS-Security is not in the Fast DDS of the ROS wheels: asked for, every uvms process refuses.

The first test is the evidence (and fails the day a wheel brings the security plugins, when
secured runs should be supported instead): with a complete keystore in the sros2 layout, made by
openssl, rmw_fastrtps cannot create a node. The others: `uvms run` and each node executable
refuse ROS_SECURITY_ENABLE with one line and exit code 2, never run unsecured, never a traceback.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from uvms_ros.security import SECURITY_EXIT_CODE, security_refusal

REPO = Path(__file__).resolve().parents[2]
ENCLAVE = "/uvms"
NODE_MODULES = (
    "uvms_plant",
    "uvms_planner",
    "uvms_controller",
    "uvms_controller.allocator",
    "uvms_bringup.recorder",
)

SECURED_NODE = """
import rclpy
rclpy.init()
try:
    rclpy.create_node("secured_probe")
except Exception as error:
    print(f"refused: {error}")
else:
    print("created")
"""


def openssl(*args: str, cwd: Path) -> None:
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True, timeout=60)


def make_keystore(root: Path) -> Path:
    """A keystore of one enclave in the sros2 layout: one CA for identity and permissions."""
    enclave = root / "enclaves" / ENCLAVE.strip("/")
    enclave.mkdir(parents=True)
    ec = ("-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes")
    openssl(
        "req",
        "-x509",
        *ec,
        "-keyout",
        "ca.key.pem",
        "-out",
        "ca.cert.pem",
        "-days",
        "2",
        "-subj",
        "/CN=uvms_ca",
        cwd=root,
    )
    openssl(
        "req",
        *ec,
        "-keyout",
        str(enclave / "key.pem"),
        "-out",
        "node.csr",
        "-subj",
        "/CN=uvms",
        cwd=root,
    )
    openssl(
        "x509",
        "-req",
        "-in",
        "node.csr",
        "-CA",
        "ca.cert.pem",
        "-CAkey",
        "ca.key.pem",
        "-CAcreateserial",
        "-out",
        str(enclave / "cert.pem"),
        "-days",
        "2",
        cwd=root,
    )
    for name in ("identity_ca.cert.pem", "permissions_ca.cert.pem"):
        shutil.copy(root / "ca.cert.pem", enclave / name)
    for name in ("governance", "permissions"):
        (root / f"{name}.xml").write_text("<dds/>\n")
        openssl(
            "smime",
            "-sign",
            "-text",
            "-in",
            f"{name}.xml",
            "-out",
            str(enclave / f"{name}.p7s"),
            "-signer",
            "ca.cert.pem",
            "-inkey",
            "ca.key.pem",
            cwd=root,
        )
    return root


def secured_env(**extra: str) -> dict[str, str]:
    return dict(os.environ, ROS_SECURITY_ENABLE="true", ROS_SECURITY_STRATEGY="Enforce", **extra)


def run_secured(*args: str) -> subprocess.CompletedProcess[str]:
    """``python *args`` from the repository with ROS_SECURITY_ENABLE=true (Enforce)."""
    return subprocess.run(
        [sys.executable, *args],
        cwd=REPO,
        env=secured_env(),
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


@pytest.mark.skipif(shutil.which("openssl") is None, reason="openssl is not installed")
def test_the_wheels_fast_dds_cannot_create_a_secured_participant(tmp_path):
    keystore = make_keystore(tmp_path / "keystore")
    env = secured_env(ROS_SECURITY_KEYSTORE=str(keystore), ROS_SECURITY_ENCLAVE_OVERRIDE=ENCLAVE)
    result = subprocess.run(
        [sys.executable, "-c", SECURED_NODE],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert "refused:" in result.stdout, result.stdout + result.stderr
    assert "doesn't have the security libraries" in result.stdout


@pytest.mark.parametrize("module", NODE_MODULES)
def test_each_node_refuses_a_secured_run_with_one_line(module):
    result = run_secured("-m", module)
    assert result.returncode == SECURITY_EXIT_CODE, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "DDS-Security is not available" in lines[0], result.stderr


def test_uvms_run_refuses_a_secured_run_before_anything_starts(tmp_path):
    out = tmp_path / "out"
    result = run_secured(
        "-m", "uvms_bringup.cli", "run", "--scenario", "paper_arc", "--case", "proposed_c1",
        "--out", str(out),
    )  # fmt: skip
    assert result.returncode == SECURITY_EXIT_CODE
    assert result.stderr.strip().splitlines() == [
        "uvms run: ROS_SECURITY_ENABLE=true: " + security_refusal(secured_env()).split(": ", 1)[1]
    ]
    assert not out.exists()


@pytest.mark.parametrize("value", ["true", "True", "1", "yes"])
def test_any_request_for_security_is_refused(value):
    assert security_refusal({"ROS_SECURITY_ENABLE": value}) is not None


@pytest.mark.parametrize("value", ["", "false", "0"])
def test_no_request_for_security_runs(value):
    assert security_refusal({"ROS_SECURITY_ENABLE": value}) is None
    assert security_refusal({}) is None
