"""Seeded variations of a scenario for Monte Carlo runs (issue 5).

Each variation k of a base scenario draws, from ``numpy.random.default_rng(seed + k)``:

* the ocean current: speed uniform in [0, 2 V] with V the base speed (0.2 m/s -> [0, 0.4]), a
  direction uniform in the horizontal NED plane, and a Gauss–Markov variation (σ = 0.02 m/s,
  τ = 20 s, bounded to ±0.05 m/s) seeded per variation;
* the payload mass: uniform in [0, 2 m_p] (the volume scaled with it);
* the controller's model error: every dynamic parameter × (1 ± 0.1), signs drawn per parameter
  (``model_error: {random: 0.1, seed: ...}``).

A variation is a scenario mapping that ``extends`` the base, written next to the run's outputs, so
every Monte Carlo run can be repeated on its own with ``uvms run --scenario <that file>``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .scenario import Scenario


def variation(base: Scenario, index: int, seed: int = 0) -> dict[str, Any]:
    """The override mapping of variation ``index`` (an ``extends`` scenario of ``base``)."""
    rng = np.random.default_rng(seed + index)
    speed0 = float(np.linalg.norm(np.asarray(base.current["velocity_ned_m_s"], dtype=float)))
    speed = rng.uniform(0.0, 2.0 * speed0)
    heading = rng.uniform(-np.pi, np.pi)
    current = [float(speed * np.cos(heading)), float(speed * np.sin(heading)), 0.0]
    mass0, volume0 = base.payload.mass_kg, base.payload.volume_m3
    factor = rng.uniform(0.0, 2.0)
    return {
        "extends": base.source.stem,
        "name": f"{base.name}_mc{index:03d}",
        "summary": f"Monte Carlo variation {index} (seed {seed + index}) of {base.name}",
        "disturbances": {
            "current": {
                "velocity_ned_m_s": current,
                "gauss_markov": {
                    "time_constant_s": 20.0,
                    "sigma_m_s": 0.02,
                    "max_deviation_m_s": 0.05,
                    "seed": seed + index,
                },
            },
            "payload": {
                "mass_kg": float(mass0 * factor),
                "volume_m3": float(volume0 * factor),
                "attach_time_s": base.payload.attach_time_s,
            },
        },
        "model_error": {"random": 0.1, "seed": seed + index},
    }


def write_variation(base: Scenario, index: int, seed: int, folder: Path) -> Path:
    """Write variation ``index`` as ``folder/<name>.yaml``, beside the resolved base scenario."""
    data = variation(base, index, seed)
    folder.mkdir(parents=True, exist_ok=True)
    base_copy = folder / base.source.name
    if not base_copy.exists():
        base_copy.write_text(yaml.safe_dump(dict(base.raw), sort_keys=False))
    path = folder / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
