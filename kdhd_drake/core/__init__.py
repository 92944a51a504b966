"""The pure-NumPy core: the paper's equations, the control law, the robots' kinematics, metrics and
the paper's data. Nothing in this package imports pydrake (``tests/core/test_layers.py`` checks it).

* :mod:`.fractional`: Grünwald–Letnikov weights and differentiator (eqs. 1–5); :mod:`.discretizations`:
  every discretisation of s^alpha behind one filter interface.
* :mod:`.impedance`: KD, KDHD, KDHDc (eqs. 6, 10, 24), principal frame (8, 9, 11), tuning (17, 21, 22),
  the parallel and serial effort maps (6, 13, 14).
* :mod:`.control`: the robot-kinematics interface and one controller sample as a pure function;
  :mod:`.task_space`: translation, Schoenflies motion and the whole pose; :mod:`.rotation`: SO(3)
  and the orientation errors.
* :mod:`.puu3_kinematics`, :mod:`.stewart_kinematics`: closed-form kinematics and statics of the
  3-PUU (eq. 7) and of the Gough–Stewart platform (its design declared once, :class:`~.stewart_kinematics.StewartDesign`).
* :mod:`.linear_analysis`: the sampled loop linearised (modes, rendered impedance); :mod:`.hardware`:
  encoders, noise, filters and actuator limits; :mod:`.linalg`: small solves.
* :mod:`.metrics`, :mod:`.contact_metrics`, :mod:`.extrapolation`: Table 3 metrics (eq. 23, Section
  5.2), contact metrics, Richardson extrapolation in the plant step.
* :mod:`.paper`, :mod:`.table3`: the paper's Table 3 and claims, and our rows against them.
* :mod:`.fields`: config fields that document themselves; :mod:`.checks`, :mod:`.errors`: argument
  checks and the errors they raise.
"""
