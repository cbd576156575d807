"""Reading controller gains from configuration: vectors of the right length, finite, >= 0.

A gain may be given as one number (the same for every component) or as a list of the full length;
anything else is refused with a message naming the key and the rule.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from uvms_model.config_reader import ConfigReader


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
    reader = ConfigReader(config, GainError, where=where, allowed=names)
    return {
        name: (
            reader.vector(name, sizes[name], at_least=0.0, broadcast=True)
            if name in sizes
            else reader.number(name, at_least=0.0)
        )
        for name in names
    }
