"""The UVMS topic contract: names, types, QoS, frames, units, message <-> numpy (issue 4).

* ``msg_defs.topics``: every topic once (``TOPICS``), the frame ids (``map_ned``,
  ``base_link_fsd``), the QoS profiles, ``type_name`` for the recorder, and which topics a real
  vehicle bridge serves and which exist only in simulation.
* ``msg_defs.convert``: one conversion pair per payload (UvmsState, ControlReference, τ, ground
  truth, clock, internals) and ``MessageError`` for anything that breaks the contract.
* ``msg_defs.endpoints``: publishers and subscriptions built from a contract topic.
* ``msg_defs.matching``: joining the messages of one lockstep step by their exact stamp.
* ``msg_defs.parameters``: declaring node parameters from their YAML defaults with descriptors,
  and refusing bad values with the reason.
* ``msg_defs.diagnostics``: the /diagnostics levels, keys and the plant's run-state messages.
"""
