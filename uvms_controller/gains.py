"""Reading controller gains from configuration: vectors of the right length, finite, >= 0.

A gain may be given as one number (the same for every component) or as a list of the full length;
anything else is refused with a message naming the key and the rule.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np


class GainError(ValueError):
    """A controller gain is missing, of the wrong length, negative or not finite."""


def read_gains(
    cls: type, config: Mapping[str, Any], sizes: Mapping[str, int], where: str
) -> dict[str, Any]:
    """Field values of the gains dataclass ``cls`` read from ``config``.

    ``sizes`` maps each vector field to its length; the other fields are scalars. ``where`` is the
    configuration path used in error messages (``c1``).
    """
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(config) - set(names))
    if unknown:
        raise GainError(f"{where}.{unknown[0]}: unknown gain (known: {', '.join(names)})")
    values: dict[str, Any] = {}
    for name in names:
        if name not in config:
            raise GainError(f"{where}.{name}: missing")
        key = f"{where}.{name}"
        raw = config[name]
        values[name] = _vector(raw, sizes[name], key) if name in sizes else _scalar(raw, key)
    return values


def _scalar(raw: Any, key: str) -> float:
    if (
        isinstance(raw, bool)
        or not isinstance(raw, int | float)
        or not math.isfinite(raw)
        or raw < 0
    ):
        raise GainError(f"{key}: expected a finite number >= 0, got {raw!r}")
    return float(raw)


def _vector(raw: Any, size: int, key: str) -> np.ndarray:
    if isinstance(raw, int | float) and not isinstance(raw, bool):
        raw = [raw] * size
    try:
        arr = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise GainError(f"{key}: expected {size} numbers, got {raw!r}") from None
    if arr.shape != (size,):
        raise GainError(f"{key}: expected one number or {size} numbers, got {raw!r}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise GainError(f"{key}: expected finite numbers >= 0, got {raw!r}")
    return arr
