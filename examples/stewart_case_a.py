"""The paper's case study A in six coordinates, on the Gough–Stewart platform (6-UPS).

    python examples/stewart_case_a.py --out examples_out/stewart [--jobs 2] [--no-recording]

scenarios/stewart_case_a.yaml: the four-phase trapezoid applied to a pose displacement (30 mm along
x, y, z and 5 degrees in roll, pitch and yaw), t_ramp 0.5 and 1 s, KD against KDHD and KDHDc with the
three Table 2 comparisons (18 runs). Writes stewart_table.md / .csv (the paper's metrics per
coordinate: the largest force of each leg, the total effort, the largest error, the IAE and the
settling time within 2% of the displacement), stewart_claims.md (the paper's claims counted here),
stewart_coordinates.png and stewart_forces.png (comparison I, t_ramp 0.5 s) and stewart_case_a.html
(a Meshcat recording, KDHD). The study itself: examples/case_a_study.py.
"""

import numpy as np
from case_a_study import Study, main

from kdhd_drake.app.cli import script_parser
from kdhd_drake.scenario.cases import shipped_scenario
from kdhd_drake.scenario.files import with_changes

STUDY = Study(scenario="stewart_case_a", prefix="stewart", components=("rx", "ry", "rz", "x", "y", "z"),
              displacements=(np.radians(5.0),) * 3 + (0.03,) * 3, effort="leg", effort_unit="N",
              what="Case A in six coordinates", sizes="(30 mm, 5 deg)", units="rx, ry, rz [mrad], x, y, z [mm]",
              coordinates_title="Stewart platform, case A in six coordinates (comparison I)",
              forces_title="Stewart platform: leg forces (comparison I, t_ramp 0.5 s)")


def record(path, law="KDHD"):
    """A Meshcat recording of case A (comparison I, t_ramp 0.5 s), as a page that plays offline."""
    from kdhd_drake.app.animation import record_scenario

    record_scenario(path, with_changes(shipped_scenario("stewart_case_a"), {"controller.law": law}),
                    camera_W=[0.6, -0.7, 0.5], target_W=[0.0, 0.0, 0.15], lift_m=0.05)


if __name__ == "__main__":
    ap = script_parser(__doc__)
    ap.add_argument("--out", default="examples_out/stewart", help="output folder")
    ap.add_argument("--jobs", type=int, default=None, help="parallel runs (default: all cores)")
    ap.add_argument("--no-recording", action="store_true", help="skip stewart_case_a.html")
    main(STUDY, ap.parse_args(), record)
