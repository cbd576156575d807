"""Where the package's configuration lives, in a source checkout and in a colcon install.

A source checkout (or an editable pip install) uses ``<repo>/config``; a colcon install uses
``<prefix>/share/uvms/config``. ``UVMS_CONFIG_DIR`` overrides both.
"""

import os
import sys
from pathlib import Path
from typing import Any

import yaml

_REPO_CONFIG = Path(__file__).resolve().parent.parent / "config"


def config_dir() -> Path:
    """Return the folder holding description/, scenarios/, params/ and planner/."""
    override = os.environ.get("UVMS_CONFIG_DIR")
    if override:
        return Path(override)
    if _REPO_CONFIG.is_dir():
        return _REPO_CONFIG
    for prefix in (sys.prefix, *os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        candidate = Path(prefix) / "share" / "uvms" / "config"
        if prefix and candidate.is_dir():
            return candidate
    raise FileNotFoundError(
        "cannot find the uvms config folder: set UVMS_CONFIG_DIR or source the colcon install"
    )


def ros_parameters(node: str, path: Path | None = None) -> dict[str, Any]:
    """The ``ros__parameters`` block of ``node`` in a ROS 2 parameter file.

    Default file: config/params/<node without the uvms_ prefix>.yaml, the node's defaults.
    """
    path = path or config_dir() / "params" / f"{node.removeprefix('uvms_')}.yaml"
    data = yaml.safe_load(Path(path).read_text())
    try:
        return dict(data[node]["ros__parameters"])
    except (KeyError, TypeError):
        raise ValueError(f"{path}: no '{node}: ros__parameters:' block") from None


def overlaid_parameters(node: str, overlay: Path) -> dict[str, Any]:
    """The defaults of ``node`` (:func:`ros_parameters`) with a parameter file's values over
    them, nested blocks merged key by key: what the node gets from ``--params-file overlay``
    (each nested key is a parameter of its own, ``c1.k_s``)."""
    return _merged(ros_parameters(node), ros_parameters(node, overlay))


def _merged(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        nested = isinstance(value, dict) and isinstance(out.get(key), dict)
        out[key] = _merged(out[key], value) if nested else value
    return out


def default_description_path() -> Path:
    """The default UVMS description: BlueROV2 Heavy + 3-joint arm (MATH.md 1.1, 2.3)."""
    return config_dir() / "description" / "bluerov2_heavy_rrr.yaml"
