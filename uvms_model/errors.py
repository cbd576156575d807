"""Typed errors of the UVMS model: each message names the file, the key, the value and the rule."""


class DescriptionError(ValueError):
    """A vehicle/arm description (URDF + hydrodynamic YAML) is missing, malformed or unphysical."""
