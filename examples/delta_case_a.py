"""The paper's case study A on a Delta robot (robot: !ClosedChain, models/delta.sdf), or on the
planar five-bar (--robot five_bar, models/five_bar.sdf: 50 mm along x and y).

    python examples/delta_case_a.py --out examples_out/delta [--robot five_bar] [--jobs 2] [--no-recording]

scenarios/delta_case_a.yaml: the four-phase trapezoid (0.1 m along x, y and z, as the paper's),
t_ramp 0.5 and 1 s, KD against KDHD and KDHDc with the three Table 2 comparisons (18 runs), the
tuning masses from the Delta's task-space inertia at the start. Writes delta_table.md / .csv (the
paper's metrics: the largest torque of each shoulder, the total effort, and per coordinate the
largest error, the IAE and the settling time within 2% of the displacement), delta_claims.md (the
paper's claims counted here), delta_coordinates.png and delta_forces.png (comparison I, t_ramp
0.5 s) and delta_case_a.html (a Meshcat recording, KDHD). The study itself: examples/case_a_study.py.
"""

from case_a_study import Study, main

from kdhd_drake.app.cli import script_parser
from kdhd_drake.scenario.cases import shipped_scenario
from kdhd_drake.scenario.files import with_changes

STUDY = Study(scenario="delta_case_a", prefix="delta", components=("x", "y", "z"), displacements=(0.1, 0.1, 0.1),
              effort="joint", effort_unit="N m", what="Case A on the Delta", sizes="(0.1 m along x, y, z)", units="x, y, z [mm]",
              coordinates_title="Delta robot, case A (comparison I)",
              forces_title="Delta robot: shoulder torques (comparison I, t_ramp 0.5 s)")


FIVE_BAR = Study(scenario="five_bar_case_a", prefix="five_bar", components=("x", "y"), displacements=(0.05, 0.05),
                 effort="joint", effort_unit="N m", what="Case A on the five-bar", sizes="(50 mm along x, y)", units="x, y [mm]",
                 coordinates_title="Planar five-bar, case A (comparison I)",
                 forces_title="Planar five-bar: base joint torques (comparison I, t_ramp 0.5 s)")
STUDIES = {"delta": STUDY, "five_bar": FIVE_BAR}
CAMERAS = {"delta": ([1.0, -1.2, 0.2], [0.0, 0.0, -0.45]), "five_bar": ([0.0, 0.3, 0.9], [0.0, 0.3, 0.0])}


def record(path, study=STUDY, law="KDHD"):
    """A Meshcat recording of case A (comparison I, t_ramp 0.5 s), as a page that plays offline."""
    from kdhd_drake.app.animation import record_scenario

    camera, target = CAMERAS[study.prefix]
    record_scenario(path, with_changes(shipped_scenario(study.scenario), {"controller.law": law}), camera_W=camera, target_W=target,
                    lift_m=0.0)


if __name__ == "__main__":
    ap = script_parser(__doc__)
    ap.add_argument("--out", default="examples_out/delta", help="output folder")
    ap.add_argument("--jobs", type=int, default=None, help="parallel runs (default: all cores)")
    ap.add_argument("--robot", choices=tuple(STUDIES), default="delta", help="the closed chain")
    ap.add_argument("--no-recording", action="store_true", help="skip the Meshcat recording (delta_case_a.html)")
    args = ap.parse_args()
    main(STUDIES[args.robot], args, lambda path: record(path, STUDIES[args.robot]))
