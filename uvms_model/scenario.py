"""A simulation scenario: the UVMS, initial state, EE path, disturbances, model error, timing.

One YAML file per scenario (config/scenarios/). ``extends: <name>`` starts from another scenario
of the same folder and overrides what the file gives (mappings merge key by key, except
``trajectory`` and ``model_error``, which are replaced whole; anything else is replaced), so a
variant states only how it differs. The sections:

* ``description``: the description YAML, relative to the config folder (default: the BlueROV2
  Heavy + RRR arm).
* ``duration_s``: simulated time [s].
* ``initial``: ``joint_positions_deg`` q0, ``vehicle_rpy_deg`` (φ0, θ0, ψ0), ``ee_position_m`` and
  ``ee_rpy_deg`` (the article's initial EE pose). MATH.md 7.2 turns these into the constant tool
  rotation R_tool = (R_B^I R_B^0 R_03(q0))ᵀ R_d and the vehicle position
  η1,0 = x_ee,0 − R_B^I r_BE^B.
* ``trajectory``: the EE path, read by uvms_planner.trajectory.
* ``disturbances``: ``current``, ``payload``, ``sensor_noise`` (uvms_model.disturbances).
* ``model_error``: the controller's nominal model: ``{scale: 0.1}`` (every dynamic parameter
  × (1 − 0.1), MATH.md 2.2) or ``{random: 0.1, seed: 1}`` (× (1 ± 0.1), signs drawn per parameter).
* ``timing``: ``control_rate_hz`` and ``plant_step_s`` (the plant's RK4 step).

Errors are :class:`ScenarioError` naming the file and the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .description import UvmsDescription, load_description
from .disturbances import CurrentModel, DisturbanceError, PayloadSpec, SensorNoise
from .errors import DescriptionError
from .frames import rotation_from_rpy
from .kinematics import Kinematics
from .paths import config_dir
from .state import UvmsState


class ScenarioError(ValueError):
    """A scenario file is missing, malformed, or describes an impossible run."""


_SECTIONS = {
    "extends",
    "name",
    "summary",
    "description",
    "duration_s",
    "initial",
    "trajectory",
    "disturbances",
    "model_error",
    "timing",
}
_REPLACED_WHOLE = {"trajectory", "model_error"}  # a variant's section replaces the base's
_INITIAL = {"joint_positions_deg", "vehicle_rpy_deg", "ee_position_m", "ee_rpy_deg"}
_DISTURBANCES = {"current", "payload", "sensor_noise"}
_TIMING = {"control_rate_hz", "plant_step_s"}


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario; the description has the tool rotation of MATH.md 7.2 applied."""

    name: str
    source: Path
    description: UvmsDescription
    duration_s: float
    initial_state: UvmsState
    trajectory: Mapping[str, Any]
    current: Mapping[str, Any]
    payload: PayloadSpec
    sensor_noise: Mapping[str, Any]
    model_error: Mapping[str, Any]
    control_rate_hz: float
    plant_step_s: float
    raw: Mapping[str, Any] = field(repr=False)

    @property
    def control_period_s(self) -> float:
        """The control period 1 / control_rate_hz [s]."""
        return 1.0 / self.control_rate_hz

    @property
    def steps(self) -> int:
        """Control periods in the run."""
        return round(self.duration_s * self.control_rate_hz)

    def current_model(self) -> CurrentModel:
        """A fresh (reset, seeded) ocean current model."""
        return CurrentModel.from_config(self.current)

    def noise_model(self) -> SensorNoise:
        """The sensor noise model (all zero when the scenario has none)."""
        return SensorNoise.from_config(self.sensor_noise)

    def nominal_description(self) -> UvmsDescription:
        """The controller's model: the true description with the configured parameter error."""
        if "scale" in self.model_error:
            return self.description.scaled(1.0 - float(self.model_error["scale"]))
        return self.description.perturbed(
            float(self.model_error["random"]), int(self.model_error.get("seed", 0))
        )


def _fail(source: Path, key: str, rule: str) -> ScenarioError:
    return ScenarioError(f"{source}: key '{key}': {rule}")


def _mapping(source: Path, data: Any, key: str, allowed: set[str]) -> Mapping[str, Any]:
    if not isinstance(data, Mapping):
        raise _fail(source, key, f"expected a mapping, got {data!r}")
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise _fail(source, f"{key}.{unknown[0]}" if key else unknown[0], "unknown key")
    return data


def _number(source: Path, data: Mapping[str, Any], key: str, where: str) -> float:
    if key not in data:
        raise _fail(source, f"{where}{key}", "missing")
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(source, f"{where}{key}", f"expected a finite number, got {value!r}")
    if value <= 0:
        raise _fail(source, f"{where}{key}", f"expected a positive number, got {value}")
    return float(value)


def _vector(source: Path, data: Mapping[str, Any], key: str, where: str) -> np.ndarray:
    if key not in data:
        raise _fail(source, f"{where}{key}", "missing")
    try:
        arr = np.asarray(data[key], dtype=float)
    except (TypeError, ValueError):
        raise _fail(source, f"{where}{key}", f"expected 3 numbers, got {data[key]!r}") from None
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise _fail(source, f"{where}{key}", f"expected 3 finite numbers, got {data[key]!r}")
    return arr


def initial_state_and_tool(
    description: UvmsDescription,
    q0: np.ndarray,
    vehicle_rpy: np.ndarray,
    ee_position: np.ndarray,
    ee_rpy: np.ndarray,
) -> tuple[UvmsState, np.ndarray]:
    """MATH.md 7.2: the initial state at rest and R_tool (3, 3) so that the EE pose is exact.

    Angles in rad; positions in NED [m].
    """
    plain = Kinematics(description.with_tool_rotation(np.eye(3)))
    at_origin = UvmsState.from_eta(np.r_[np.zeros(3), vehicle_rpy], q0)
    p_ee, R_ee = plain.ee_pose(at_origin.q_pin)
    R_tool = R_ee.T @ rotation_from_rpy(ee_rpy)
    return UvmsState.from_eta(np.r_[ee_position - p_ee, vehicle_rpy], q0), R_tool


def _merged(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in override.items():
        mergeable = isinstance(value, Mapping) and isinstance(out.get(key), Mapping)
        if mergeable and key not in _REPLACED_WHOLE:
            out[key] = _merged(out[key], value)
        else:
            out[key] = value
    return out


def _read(source: Path, seen: tuple[Path, ...] = ()) -> dict[str, Any]:
    """The scenario mapping of a file, with ``extends`` resolved (cycles refused)."""
    try:
        raw = yaml.safe_load(source.read_text())
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read: {exc.strerror}") from exc
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{source}: not valid YAML: {exc}") from exc
    top = dict(_mapping(source, raw, "", _SECTIONS))
    if "extends" not in top:
        return top
    base_path = source.parent / f"{top.pop('extends')}.yaml"
    if base_path.resolve() in seen:
        raise _fail(source, "extends", f"cycle through {base_path}")
    return _merged(_read(base_path, (*seen, source.resolve())), top)


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario YAML; the description it names is loaded too."""
    source = Path(path)
    top = _read(source, ())
    for key in ("name", "duration_s", "initial", "trajectory", "model_error", "timing"):
        if key not in top:
            raise _fail(source, key, "missing")
    description_file = config_dir() / top.get("description", "description/bluerov2_heavy_rrr.yaml")
    try:
        description = load_description(description_file)
    except DescriptionError as exc:
        raise _fail(source, "description", str(exc)) from exc

    initial = _mapping(source, top["initial"], "initial", _INITIAL)
    q0 = np.deg2rad(np.asarray(initial.get("joint_positions_deg", []), dtype=float))
    if q0.shape != (description.n_joints,) or not np.all(np.isfinite(q0)):
        raise _fail(
            source,
            "initial.joint_positions_deg",
            f"expected {description.n_joints} finite angles, "
            f"got {initial.get('joint_positions_deg')!r}",
        )
    if np.any(q0 < description.q_min) or np.any(q0 > description.q_max):
        raise _fail(source, "initial.joint_positions_deg", "outside the joint limits")
    vehicle_rpy = np.deg2rad(_vector(source, initial, "vehicle_rpy_deg", "initial."))
    ee_position = _vector(source, initial, "ee_position_m", "initial.")
    ee_rpy = np.deg2rad(_vector(source, initial, "ee_rpy_deg", "initial."))
    state, R_tool = initial_state_and_tool(description, q0, vehicle_rpy, ee_position, ee_rpy)

    disturbances = _mapping(source, top.get("disturbances", {}), "disturbances", _DISTURBANCES)
    current = disturbances.get("current", {"velocity_ned_m_s": [0.0, 0.0, 0.0]})
    noise = disturbances.get("sensor_noise", {})
    try:
        CurrentModel.from_config(current)
        SensorNoise.from_config(noise)
        payload = PayloadSpec.from_config(
            disturbances.get("payload", {"mass_kg": 0.0, "volume_m3": 0.0})
        )
    except DisturbanceError as exc:
        raise _fail(source, "disturbances", str(exc)) from exc

    model_error = _mapping(source, top["model_error"], "model_error", {"scale", "random", "seed"})
    kinds = [k for k in ("scale", "random") if k in model_error]
    if len(kinds) != 1:
        raise _fail(source, "model_error", "give exactly one of 'scale' or 'random'")
    error = model_error[kinds[0]]
    if isinstance(error, bool) or not isinstance(error, int | float) or not 0 <= error < 1:
        raise _fail(
            source, f"model_error.{kinds[0]}", f"expected a number in [0, 1), got {error!r}"
        )

    timing = _mapping(source, top["timing"], "timing", _TIMING)
    rate = _number(source, timing, "control_rate_hz", "timing.")
    plant_step = _number(source, timing, "plant_step_s", "timing.")
    period = 1.0 / rate
    if abs(period / plant_step - round(period / plant_step)) > 1e-9 or plant_step > period:
        raise _fail(
            source, "timing.plant_step_s", f"must divide the control period {period} s evenly"
        )
    duration = _number(source, top, "duration_s", "")
    if not isinstance(top["trajectory"], Mapping):
        raise _fail(source, "trajectory", "expected a mapping")
    return Scenario(
        name=str(top["name"]),
        source=source,
        description=description.with_tool_rotation(R_tool),
        duration_s=duration,
        initial_state=state,
        trajectory=top["trajectory"],
        current=current,
        payload=payload,
        sensor_noise=noise,
        model_error=model_error,
        control_rate_hz=rate,
        plant_step_s=plant_step,
        raw=top,
    )


def scenario_path(name_or_path: str | Path) -> Path:
    """A scenario file by path, or by name in config/scenarios (``paper_arc``)."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        return path
    return config_dir() / "scenarios" / f"{name_or_path}.yaml"
