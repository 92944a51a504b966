"""The pure-NumPy core: the paper's equations, the control law, the 3-PUU kinematics, metrics and
the paper's data. Nothing in this package imports pydrake (``tests/core/test_layers.py`` checks it).

* :mod:`.fractional`: Grünwald–Letnikov weights and differentiator (eqs. 1–5).
* :mod:`.impedance`: KD, KDHD, KDHDc (eqs. 6, 10, 24), principal frame (8, 9, 11), tuning (17, 21, 22),
  the parallel and serial effort maps (6, 13, 14).
* :mod:`.control`: the robot-kinematics interface and one controller sample as a pure function.
* :mod:`.puu3_kinematics`: closed-form IK, FK, Jacobian (eq. 7) and statics of the 3-PUU.
* :mod:`.metrics`: Table 3 metrics (eq. 23 and Section 5.2).
* :mod:`.paper`, :mod:`.table3`: the paper's Table 3 and claims, and our rows against them.
"""
