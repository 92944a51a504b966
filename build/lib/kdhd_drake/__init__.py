"""kdhd-drake: fractional-order (KD, KDHD, KDHDc) impedance control of robots on Drake.

Layers, each importing only those before it: :mod:`.core` (pure NumPy, no Drake),
:mod:`.systems` (Drake systems, one per module), :mod:`.robots` (the 3-PUU and serial robots behind
one interface), :mod:`.scenario` (schema, resolve, diagram, run) and :mod:`.app` (CLI, reproduce,
report, figures).
"""
