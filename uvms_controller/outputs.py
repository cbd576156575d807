"""The controller's optional commands for hardware drivers (msg_defs.topics HARDWARE_COMMANDS).

``thruster_output``: ``none``; ``force``: the body wrench τ_v (FSD) allocated to the thrusters
of the scenario's true description (the thrusters are hardware, not the nominal model) with
saturation, u = clip(B_T⁺ τ_v) [N] in thruster order (uvms_model.thrusters, the plant's
allocation); ``pwm``: those forces as ESC PWM commands w(u) [us] through the thrust curve
(uvms_model.thrust_curve; 0 N -> 1500 us neutral, within the table's PWM limits).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from uvms_model.scenario import Scenario
from uvms_model.thrust_curve import ThrustCurve, load_thrust_curve, thrust_curve_path
from uvms_model.thrusters import ThrusterAllocation

THRUSTER_OUTPUTS: Final = ("none", "force", "pwm")


class ThrusterCommands:
    """Per-thruster commands (k,) of a body wrench τ_v (6,) [N, N m] in FSD: forces [N] or PWM
    [us] (``curve`` given)."""

    def __init__(self, allocation: ThrusterAllocation, curve: ThrustCurve | None):
        self.allocation, self.curve = allocation, curve

    def commands(self, tau_v: NDArray[np.float64]) -> NDArray[np.float64]:
        """u = clip(B_T⁺ τ_v) [N], or w(u) [us] with the curve."""
        u = self.allocation.allocate(tau_v).u
        return u if self.curve is None else self.curve.pwm(u)


def thruster_commands_from_parameters(
    scenario: Scenario, values: Mapping[str, Any]
) -> ThrusterCommands | None:
    """The node's thruster commands (``thruster_output``, ``thrust_curve``); None for ``none``.
    ThrustCurveError (a ValueError) names a bad curve file."""
    output = values["thruster_output"]
    if output == "none":
        return None
    curve = None
    if output == "pwm":
        curve = load_thrust_curve(thrust_curve_path(values["thrust_curve"]))
    return ThrusterCommands(scenario.description.thruster_allocation(), curve)
