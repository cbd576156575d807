"""The UVMS topic contract: names, types, QoS, frames, units, message <-> numpy (issue 4)."""
