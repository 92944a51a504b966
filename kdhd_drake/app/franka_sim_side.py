"""What runs in franka-sim's own environment (it needs ``mujoco`` and ``franka_sim``, which
kdhd-drake's environment does not have; :mod:`~kdhd_drake.app.franka_sim` calls it there):

    python franka_sim_side.py model URDF OUT.xml --armature a1,...,a7
    python franka_sim_side.py serve MJCF [--host 127.0.0.1]

``model``: the physics model franka-sim runs (its ``$FR3_MJCF``), made offline from our URDF by
MuJoCo's own URDF importer: the URDF's world link and its weld dropped (franka-sim welds link0 to
the world itself), the joints' names kept (``panda_joint1..7``: franka-sim takes the prefix from
``*joint1``), a link without an inertial massless (as Drake reads it), each joint's ``armature`` the one given (the motors' reflected inertia: the
scenario's ``robot.reflected_inertia``, so that our Drake plant and franka-sim's MuJoCo model are
the same arm).

``serve``: franka-sim's single-arm server (FrankaSimServer, libfranka's protocol v10 on TCP 1337
and UDP) on ``host`` only (its own command line binds every interface), its threads switching
the GIL every 0.1 ms (not Python's 5: its command receiver then waits less than a cycle), with the FCI's
communication constraints and motion limits enforced (its --enforce-comm-constraints
--enforce-motion-limits), no gripper; until SIGTERM or Ctrl-C. The URDF it serves the client
(GetRobotModel) stays franka-sim's bundled FR3 one: libfranka refuses a URDF without
``<position_based_velocity_limits>``. Only the standard library, mujoco and franka_sim."""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys

# (run as a script, this folder is first on the path, and its franka_sim.py would shadow franka-sim's package)
sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]


def make_model(urdf: str, out: str, armature: list[float]) -> int:
    import mujoco

    text = open(urdf, encoding="utf-8").read()
    text = re.sub(r'<link name="world"\s*/>', "", text)
    text = re.sub(r'<joint name="[^"]*"\s+type="fixed">\s*<parent link="world"/>.*?</joint>', "", text, flags=re.S)
    # A link without an <inertial> is massless, as Drake reads it (MuJoCo's default would give it the
    # mass of its collision geometry at 1000 kg/m^3: the flange's cylinder, 0.29 kg at the tip).
    text = re.sub(r"(<robot[^>]*>)", r'\1<mujoco><compiler inertiafromgeom="false"/></mujoco>', text, count=1)
    model = mujoco.MjModel.from_xml_string(text)
    if armature:
        if len(armature) != model.nv:
            print(f"--armature: {len(armature)} values for {model.nv} joints", file=sys.stderr)
            return 2
        model.dof_armature[:] = armature
    names = [model.joint(i).name for i in range(model.njnt)]
    if not any(n.endswith("joint1") for n in names):
        print(f"{urdf}: no joint named *joint1 (franka-sim needs one): {names}", file=sys.stderr)
        return 2
    mujoco.mj_saveLastXML(out, model)
    return 0


def serve(mjcf: str, host: str) -> int:
    os.environ["FR3_MJCF"] = mjcf  # (read when franka-sim builds its model)
    # franka-sim's threads (physics, the state stream, the commands' receiver) share one GIL; at
    # Python's default switch interval (5 ms) the receiver can wait past the next cycle's tick for it,
    # and the sim counts the command it then takes as lost. A real FCI answers within its cycle.
    sys.setswitchinterval(1e-4)
    from franka_sim import FrankaSimServer

    server = FrankaSimServer(host=host, enable_gripper=False, enforce_comm_constraints=True, enforce_motion_limits=True)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt))
    print(f"franka-sim: serving {mjcf} on {host} (FCI constraints and motion limits enforced)", flush=True)
    try:
        server.start()  # (blocks)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    m = sub.add_parser("model")
    m.add_argument("urdf")
    m.add_argument("out")
    m.add_argument("--armature", default="", help="one value per joint, comma-separated (empty: none)")
    s = sub.add_parser("serve")
    s.add_argument("mjcf")
    s.add_argument("--host", default="127.0.0.1")
    args = parser.parse_args(argv)
    if args.command == "model":
        return make_model(args.urdf, args.out, [float(v) for v in args.armature.split(",") if v.strip()])
    return serve(args.mjcf, args.host)


if __name__ == "__main__":
    sys.exit(main())
