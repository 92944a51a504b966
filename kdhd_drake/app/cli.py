"""Command line: ``kdhd-drake run``, ``reproduce``, ``sweep``, ``tune``, ``bode``, ``impedance``, ``robot``,
``controller``, ``interactive`` and ``write-model`` (``kdhd-drake COMMAND --help``; docs/reference: cli).

Bad input gives one line on stderr naming the argument or parameter, and exit code 2.
An unhealthy simulation gives one line and exit code 3.
"""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path

from ..core.errors import ConfigError, SimulationHealthError, UnstableGainsError, WorkspaceError
from ..scenario.drivers import DRIVERS

# What an interrupted command leaves behind (every file is written whole or not at all).
INTERRUPTED = {
    "sweep": "the runs that finished are kept in results.parquet (a rerun resumes from them); none is half-written",
    "tune": "the study is lost: no trial table or best.yaml was written",
    "reproduce": "the previous results folder is untouched",
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """The description as written (whole paragraphs, line breaks kept), and each option's default
    where its help does not already say it."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text or action.default in (None, False, argparse.SUPPRESS) or not action.option_strings:
            return text
        return f"{text} (default: %(default)s)"


def script_parser(doc: str) -> argparse.ArgumentParser:
    """The parser of an example or benchmark script: its whole module docstring as the description
    (not a first line cut mid-sentence) and each option's default in ``--help``."""
    return argparse.ArgumentParser(description=doc, formatter_class=_HelpFormatter)


def _positive_float(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return v


def _positive_int(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="kdhd-drake", description="Fractional-order (KDHD) impedance control of robots on Drake: "
                                               "the paper's 3-PUU and serial robots from SDF models.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.add_parser = functools.partial(sub.add_parser, formatter_class=_HelpFormatter)
    sub.required = True
    r = sub.add_parser("run", help="run one scenario YAML and write signals.csv, metrics.json and a plot")
    r.add_argument("scenario", help="scenario YAML file (see scenarios/)")
    r.add_argument("--out", required=True, help="output folder")
    r.add_argument("--extrapolate", action="store_true",
                   help="run twice (plant step h and h/2, or CENIC accuracy a and a/10) and report every metric "
                        "extrapolated to the limit with its error estimate (in metrics.json)")
    r.add_argument("--strict", action="store_true",
                   help="refuse to run gains the linear analysis at the start pose finds unstable (the start gains or a "
                        "scheduled set; without it each is a warning, and in metrics.json)")
    rp = sub.add_parser("reproduce", help="reproduce the paper's case studies into a folder")
    rp.add_argument("--out", default="results", help="output folder (default: results)")
    rp.add_argument("--jobs", type=_positive_int, default=None, help="parallel runs (default: all cores)")
    rp.add_argument("--no-animation", action="store_true", help="skip the Meshcat recording case_a.html")
    rp.add_argument("--no-extrapolate", action="store_true",
                    help="skip Table 3 at half the plant step and its extrapolation to the limit (12 runs fewer)")
    sw = sub.add_parser("sweep", help="run a scenario over axes of its keys; one row per run in results.parquet")
    sw.add_argument("spec", help="sweep spec YAML: its keys in docs/sweeps.md (the site's 'Sweeps and tuning'), an example in "
                                 "examples/sweep_case_a.yaml")
    sw.add_argument("--out", required=True, help="output folder (a rerun resumes what is there)")
    sw.add_argument("--jobs", type=_positive_int, default=None, help="parallel runs (default: all cores)")
    sw.add_argument("--ray", default=None, metavar="ADDRESS",
                    help="run on Ray: 'auto', 'local' or a cluster address (needs the [ray] extra)")
    tu = sub.add_parser("tune", help="optimise scenario parameters for an objective with Optuna")
    tu.add_argument("spec", help="tuning spec YAML: its keys in docs/sweeps.md (the site's 'Sweeps and tuning'), an example in "
                                 "examples/tune_case_a.yaml")
    tu.add_argument("--out", required=True, help="output folder")
    tu.add_argument("--jobs", type=_positive_int, default=None, help="trials in parallel (default: all cores)")
    tu.add_argument("--ray", default=None, metavar="ADDRESS", help="run the trials on Ray")
    bo = sub.add_parser("bode", help="the discretisations of s^alpha in frequency: bode.png, bode.csv")
    bo.add_argument("--out", required=True, help="output folder")
    bo.add_argument("--alpha", type=float, default=0.5, help="order (default 0.5)")
    bo.add_argument("--Ts", type=float, default=0.005, help="sample time [s] (default 0.005)")
    im = sub.add_parser("impedance", help="the closed loop at a pose: modes, rendered and measured impedance")
    im.add_argument("scenario", help="a scenario YAML of any robot (its start pose and gains)")
    im.add_argument("--axis", type=int, default=None, metavar="I",
                    help="the task coordinate whose impedance is drawn and measured (default: the first translation, x_W; "
                         "0 for the 3-PUU, 3 for a full pose in [w; v] order)")
    im.add_argument("--out", required=True, help="output folder")
    im.add_argument("--no-measure", action="store_true", help="only the linear prediction (no simulations)")
    im.add_argument("--frequencies", type=float, nargs="+", default=[0.5, 1.0, 2.0, 5.0, 10.0], metavar="HZ",
                    help="frequencies [Hz] of the sinusoidal forces whose measured impedance is plotted beside the prediction")
    zw = sub.add_parser("zwidth", help="the passive region (Z-width) of each law in the (K, D) and (K, HD) planes, for the "
                                       "scenario's order, discretisation and sample time, with cycles of delay")
    zw.add_argument("scenario", help="scenario YAML file")
    zw.add_argument("--out", required=True, help="output folder: zwidth.png, zwidth.csv, zwidth.md")
    zw.add_argument("--b", type=_positive_float, required=True, metavar="N_S_PER_M",
                    help="the robot's physical damping along the axis (joint friction, motor damping) [N s/m, or N m s/rad "
                         "for a rotation]: the energy a sampled law may give back must be less than it dissipates")
    zw.add_argument("--delays", type=int, nargs="+", default=[0, 1, 2], metavar="CYCLES",
                    help="cycles of computation and communication delay, one panel each (default: 0 1 2)")
    zw.add_argument("--axis", type=int, default=0, help="the task coordinate (default 0: x_W for a translation)")
    zw.add_argument("--k-max", type=_positive_float, default=None, metavar="N_PER_M",
                    help="the largest K drawn (default: just past 2 b/Ts, where even a spring alone stops being passive)")
    for name, text in (("robot", "the scenario's plant as hardware on an LCM bus: publishes its status, applies the commands"),
                       ("controller", "the scenario's controller on an LCM bus: answers each status with a command")):
        b = sub.add_parser(name, help=text)
        b.add_argument("scenario", help="scenario YAML file")
        b.add_argument("--lcm", default=None, metavar="URL",
                       help="LCM URL (default: UDP multicast with ttl=0, which stays on this machine)")
        b.add_argument("--lockstep", action="store_true",
                       help="the robot advances one control period only when the command for it has arrived (deterministic)")
        b.add_argument("--out", default=None, help="output folder")
        b.add_argument("--channel-prefix", default=None,
                       help="channels PREFIX_STATUS and PREFIX_COMMAND (default: the scenario's driver.channel_prefix: PANDA for "
                            "!PandaDriver, as the Franka driver, KDHD for !IiwaDriver)")
        b.add_argument("--messages", choices=tuple(DRIVERS), default=None,
                       help="the driver's message types, over the scenario's driver: lcmt_panda_* (!PandaDriver, the default for "
                            "the Panda model) or lcmt_iiwa_* (!IiwaDriver, any joint count, the default otherwise)")
        b.add_argument("--gravity-by", choices=("controller", "robot"), default=None,
                       help="who adds gravity compensation tau_g(q) (default: the scenario's driver.gravity_by, robot): the robot, "
                            "as Franka's FCI and KUKA FRI's torque mode do (the command leaves it out), or the controller (the "
                            "in-process run's arithmetic); both sides must agree")
        b.add_argument("--record", default=None, metavar="FILE",
                       help="write every message of the session on the bus to FILE, an LCM log (lcm-logger's format; "
                            "`kdhd-drake replay FILE SCENARIO` replays it)")
        if name == "robot":
            b.add_argument("--command-expiry", type=_positive_float, default=None, metavar="SECONDS",
                           help="the watchdog: how old the last valid command may get before the robot holds itself (default: "
                                "the scenario's driver.command_expiry_s: 0.1 s for !PandaDriver, 0.05 s for !IiwaDriver, as the "
                                "drivers)")
            b.add_argument("--lockstep-wait", type=float, default=None, metavar="SECONDS",
                           help="lock-step: how long to wait (repeating the status) for a sample's command before counting it missed "
                                "(default: the scenario's driver.lockstep_wait_s, 5 s)")
        else:
            b.add_argument("--until", type=float, default=None, metavar="SECONDS",
                           help="stop after answering the status of this time (as a crash would: for watchdog tests)")
            b.add_argument("--live-gains", action="store_true",
                           help="take gains from the bus while running: lcmt_viewer_command on PREFIX_GAINS, command_type "
                                "STATUS (0), command_data a JSON object such as {\"controller.k_P[0]\": 5000}; the keys of the "
                                "interactive page (k_P[i], k_R[i], zeta, psi, law, alpha, n), each change blended in (docs: the bus)")
            b.add_argument("--transition", type=float, default=0.2, metavar="SECONDS",
                           help="with --live-gains: each change blended in over this (0: at once)")
            b.add_argument("--automatic-error-recovery", action="store_true",
                           help="answer a reflex the robot reports (robot_mode kReflex) with an error recovery on PREFIX_RECOVER, "
                                "as libfranka's automaticErrorRecovery (without it the reflex is reported, and the program exits 4)")
    rc = sub.add_parser("recover", help="send the robot on the bus an error recovery after a reflex (a message on PREFIX_RECOVER)")
    rc.add_argument("scenario", help="the scenario YAML file the robot runs (its driver names the channels)")
    rc.add_argument("--lcm", default=None, metavar="URL", help="LCM URL (default: UDP multicast with ttl=0)")
    rc.add_argument("--channel-prefix", default=None, help="as the robot's (default: the scenario's driver)")
    rc.add_argument("--messages", choices=tuple(DRIVERS), default=None, help="as the robot's (default: the scenario's driver)")
    fr = sub.add_parser("franka", help="the scenario's controller on a Franka in libfranka's torque loop (pylibfranka)")
    fr.add_argument("scenario", help="the scenario YAML file (a Franka arm, controller.Ts 0.001; its driver: !LibfrankaDriver)")
    fr.add_argument("--robot-ip", default=None, help="the robot's address (default: the driver's; franka-sim: 127.0.0.1)")
    fr.add_argument("--realtime", choices=("enforce", "ignore"), default=None, help="libfranka's RealtimeConfig (default: the driver's)")
    fr.add_argument("--no-limit-rate", dest="limit_rate", action="store_false", default=None,
                    help="send each command as computed (without libfranka's limitRate: a step trips controller_torque_discontinuity)")
    fr.add_argument("--automatic-error-recovery", action="store_true", default=None,
                    help="after a reflex, recover and start a new motion from where the arm is (without it the program stops, exit 4)")
    fr.add_argument("--loop", choices=("cpp", "python"), default=None,
                    help="the cycle on a C++ thread (cpp) or in Python through pylibfranka (python); default: the driver's (cpp)")
    fr.add_argument("--duration", type=float, default=None, help="the run's length [s] (default: the scenario's)")
    fr.add_argument("--out", default=None, help="write signals.csv and franka_log.json here")
    fy = sub.add_parser("franka-replay", help="a kdhd-drake franka session (its --out folder) fed to the compiled law offline: "
                                              "the commands it gives against those the session sent")
    fy.add_argument("session", help="the folder kdhd-drake franka --out wrote")
    fs = sub.add_parser("franka-sim", help="franka-sim (libfranka's protocol, MuJoCo) serving the scenario's arm on 127.0.0.1, "
                                           "the FCI's rules on, until Ctrl-C")
    fs.add_argument("scenario", help="the scenario YAML file (its robot's model and reflected inertia make the physics model)")
    fs.add_argument("--venv", default=None, help="franka-sim's environment (default: $KDHD_FRANKA_SIM_VENV or ./.venv-franka-sim)")
    rp = sub.add_parser("replay", help="a session recorded on the bus (--record) fed to the scenario's controller offline")
    rp.add_argument("log", help="the LCM log (kdhd-drake robot/controller --record FILE, or lcm-logger's)")
    rp.add_argument("scenario", help="the scenario YAML file the session ran")
    rp.add_argument("--out", default=None, help="output folder: signals.csv, metrics.json, replay.json")
    rp.add_argument("--real-time", action="store_true",
                    help="the session ran in real time (commands stamped with the wall clock: their torques are not compared)")
    rp.add_argument("--channel-prefix", default=None, help="as the session's (default: the scenario's driver)")
    rp.add_argument("--messages", choices=tuple(DRIVERS), default=None, help="as the session's (default: the scenario's driver)")
    rp.add_argument("--gravity-by", choices=("controller", "robot"), default=None, help="as the session's (default: the scenario's driver)")
    it = sub.add_parser("interactive", help="the scenario in real time in the browser: gains and target on sliders, push/reset/record/stop")
    it.add_argument("scenario", help="scenario YAML file")
    it.add_argument("--port", type=_positive_int, default=None, help="Meshcat's port on localhost (default: the first free from 7000)")
    it.add_argument("--out", default="interactive_out",
                    help="folder for session.json, signals.csv and recording.html (record, and at the end)")
    it.add_argument("--record-seconds", type=float, default=10.0, metavar="SECONDS",
                    help="record: the signals and the Meshcat recording of the last this many seconds")
    it.add_argument("--duration", type=float, default=None, help="stop after this much simulated time [s] (default: the stop button)")
    it.add_argument("--transition", type=float, default=None, metavar="SECONDS",
                    help="each change on a slider (gains, alpha, n) blended in over this, without a bump (default 0.2; 0: at once)")
    mg = sub.add_parser("migrate", help="rewrite scenario files of the old form (robot: serial beside serial:, plant:) in the new one")
    mg.add_argument("files", nargs="+", metavar="FILE", help="scenario YAML files (each rewritten in place; comments are not kept)")
    mg.add_argument("--print", action="store_true", help="print the new form instead of writing it")
    wm = sub.add_parser("write-model", help="write the 3-PUU's and the Stewart platform's SDF and the Panda's URDF from their parameters")
    wm.add_argument("--out", required=True, help="folder to write them into (created if needed)")
    wm.add_argument("--overwrite-shipped", action="store_true",
                    help="allow --out to be the package's own models/ folder (in an editable install, the repository's files)")
    return p


def _warning_line(message, category, filename, lineno, line=None) -> str:
    """A warning of ours as one line (kdhd-drake: warning: ...), others as Python writes them."""
    import warnings

    from ..core.errors import ScenarioWarning, StartPoseWarning

    if issubclass(category, (ScenarioWarning, StartPoseWarning)):
        return f"kdhd-drake: warning: {message}\n"
    return warnings._formatwarning_orig(message, category, filename, lineno, line)  # noqa: SLF001


def main(argv=None) -> int:
    import warnings

    warnings.formatwarning = _warning_line  # (warnings keeps its own in _formatwarning_orig)
    args = build_parser().parse_args(argv)
    import signal
    import threading

    if args.command in ("interactive", "robot", "controller") and threading.current_thread() is threading.main_thread():
        # SIGTERM stops these long-running programs as Ctrl-C does (what they keep, kept). (Not for
        # the commands with worker pools: a pool stops its workers with SIGTERM.)
        def _terminate(signum, frame):
            raise KeyboardInterrupt
        signal.signal(signal.SIGTERM, _terminate)
    try:
        if args.command == "run":
            from .runner import run_scenario_file

            out = run_scenario_file(args.scenario, args.out, extrapolate=args.extrapolate, strict=args.strict)
            print(f"wrote {out}")
        elif args.command == "reproduce":
            from .reproduce import reproduce

            reproduce(args.out, jobs=args.jobs, animation=not args.no_animation, extrapolate=not args.no_extrapolate)
        elif args.command == "sweep":
            from .sweep import load_spec, run_sweep

            rows = run_sweep(load_spec(args.spec), args.out, jobs=args.jobs, ray=args.ray)
            failed = sum(r.get("status") != "ok" for r in rows)
            print(f"wrote {args.out}/results.parquet: {len(rows)} runs, {failed} failed")
        elif args.command == "tune":
            from .tune import load_tune_spec, run_tuning

            best = run_tuning(load_tune_spec(args.spec), args.out, jobs=args.jobs, ray=args.ray)
            print(f"best: {best}; wrote {args.out}/best.yaml")
        elif args.command == "bode":
            from .frequency import bode

            bode(args.out, args.alpha, args.Ts)
            print(f"wrote {args.out}/bode.png, bode.csv")
        elif args.command == "impedance":
            from ..scenario.files import load_scenario
            from .frequency import impedance

            impedance(args.out, load_scenario(args.scenario), args.frequencies, measure=not args.no_measure, axis=args.axis)
            print(f"wrote {args.out}/modes.md, impedance.png")
        elif args.command == "zwidth":
            from ..scenario.files import load_scenario
            from .zwidth import zwidth

            if any(d < 0 for d in args.delays):
                raise ConfigError("--delays", args.delays, "whole numbers of cycles >= 0")
            zwidth(args.out, load_scenario(args.scenario), args.b, tuple(args.delays), args.axis, args.k_max)
            print((Path(args.out) / "zwidth.md").read_text(), end="")
            print(f"wrote {args.out}/zwidth.png, zwidth.csv, zwidth.md")
        elif args.command in ("robot", "controller"):
            from ..scenario.files import load_scenario
            from .bus.controller import run_controller
            from .bus.robot import run_robot
            from .bus.transport import DEFAULT_LCM_URL

            if args.out:
                from .outputs import check_writable_dir

                check_writable_dir(args.out)
            scenario = load_scenario(args.scenario)
            url = args.lcm or DEFAULT_LCM_URL
            if args.command == "robot":
                summary = run_robot(scenario, url, args.lockstep, args.out, args.channel_prefix, args.command_expiry,
                                    lockstep_wait_s=args.lockstep_wait, messages=args.messages, gravity_by=args.gravity_by,
                                    record=args.record)
            else:
                summary = run_controller(scenario, url, args.lockstep, args.out, args.channel_prefix, until_s=args.until,
                                         messages=args.messages, gravity_by=args.gravity_by, record=args.record,
                                         live_gains=args.live_gains, transition_s=args.transition,
                                         recover=args.automatic_error_recovery)[1]
            print(f"{args.command}: {summary['samples']} samples, {summary['missed_deadlines']} missed deadlines, "
                  f"rejected {summary['rejected'] or 'none'}" + (f"; wrote {args.out}" if args.out else ""))
            if summary.get("robot_reflexes"):
                print(f"controller: the robot reported {summary['robot_reflexes']} reflex(es), {summary['statuses_in_reflex']} "
                      f"statuses in a reflex ({summary['recoveries_sent']} error recoveries sent)", file=sys.stderr)
                if not args.automatic_error_recovery:
                    return 4
        elif args.command == "franka":
            from ..scenario.files import load_scenario
            from .franka import run_franka

            summary = run_franka(load_scenario(args.scenario), args.out, args.robot_ip, args.realtime, args.limit_rate,
                                 args.automatic_error_recovery, args.duration, loop=args.loop)
            cost = summary["controller_cost_s"] or {}
            rate = summary["control_command_success_rate"] or {"min": float("nan")}
            print(f"franka: {summary['cycles']} cycles, success rate >= {rate['min']:.3f}, "
                  f"{len(summary['reflexes'])} reflex(es) {[x['names'] for x in summary['reflexes']] or ''}, "
                  f"rate limited in {summary['rate_limited_cycles']} cycles, controller {cost.get('median', 0) * 1e6:.0f} µs median"
                  + (f"; wrote {args.out}" if args.out else ""))
            if summary["reflexes"] and not args.automatic_error_recovery:
                return 4
        elif args.command == "franka-replay":
            from .franka import replay_franka

            got = replay_franka(args.session)
            print(f"franka-replay: {got['cycles']} cycles, largest difference from the commands sent "
                  f"{got['largest_command_difference_Nm']:.3g} N m")
            return 0 if got["largest_command_difference_Nm"] == 0.0 else 3
        elif args.command == "franka-sim":
            from ..scenario.files import load_scenario
            from .franka_sim import serve_scenario

            return serve_scenario(load_scenario(args.scenario), args.venv)
        elif args.command == "recover":
            from ..scenario.files import load_scenario
            from .bus.controller import send_recovery
            from .bus.transport import DEFAULT_LCM_URL

            channel = send_recovery(load_scenario(args.scenario), args.lcm or DEFAULT_LCM_URL, args.channel_prefix, args.messages)
            print(f"recover: sent an error recovery on {channel}")
        elif args.command == "replay":
            from ..scenario.files import load_scenario
            from .bus.replay import replay

            if args.out:
                from .outputs import check_writable_dir

                check_writable_dir(args.out)
            summary = replay(args.log, load_scenario(args.scenario), args.out, lockstep=not args.real_time, messages=args.messages,
                             prefix=args.channel_prefix, gravity_by=args.gravity_by)
            print(f"replay: {summary['statuses']} statuses ({summary['statuses_repeated']} of them a status the robot sent again "
                  f"while it waited for its command: not the controller's repeats of robot_log.json), {summary['samples']} "
                  f"samples; of {summary['compared']} recorded commands "
                  f"compared, {summary['equal_bit_for_bit']} equal bit for bit" + (f"; wrote {args.out}" if args.out else ""))
            if summary["compared"] != summary["equal_bit_for_bit"]:
                return 1
        elif args.command == "interactive":
            import math

            from ..scenario.files import load_scenario
            from .interactive import run_interactive

            session = run_interactive(load_scenario(args.scenario), args.port, args.out,
                                      args.duration if args.duration else math.inf, record_s=args.record_seconds,
                                      transition_s=args.transition)
            print(f"interactive: {session.t:.2f} s, {len(session.changes)} changes; wrote {args.out}/"
                  "session.json, signals.csv, recording.html")
        elif args.command == "migrate":
            from ..scenario.files import migrate_file

            for f in args.files:
                text, notes = migrate_file(f, write=not args.print)
                if args.print:
                    print(text, end="")
                done = "printed in the new form, the file left as it is" if args.print else "migrated"
                print(f"{f}: {'; '.join(notes + [done]) if args.print else ('; '.join(notes) or done)}",
                      file=sys.stderr if args.print else sys.stdout)
        elif args.command == "write-model":
            from ..robots import stewart
            from ..robots.model_files import models_dir
            from ..robots.panda_model import URDF_NAME, write_urdf
            from ..robots.puu3_model import SDF_NAMES, write_sdf
            from .outputs import ensure_writable_dir

            out = Path(args.out)
            if out.resolve() == models_dir().resolve() and not args.overwrite_shipped:
                raise ConfigError("--out", args.out, "a folder other than the package's models/ (it holds the shipped models); "
                                                     "add --overwrite-shipped to regenerate them in place")
            out = ensure_writable_dir(out)
            for leg, name in SDF_NAMES.items():
                print(write_sdf(out / name, leg_inertia=leg))
            print(write_urdf(out / URDF_NAME))
            print(stewart.write_sdf(out / stewart.SDF_NAME))
    except (ConfigError, WorkspaceError, UnstableGainsError) as err:
        print(f"kdhd-drake: error: {err}", file=sys.stderr)
        return 2
    except SimulationHealthError as err:
        print(f"kdhd-drake: simulation stopped: {err}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        said = INTERRUPTED.get(args.command, "no partial results were left")
        if args.command == "interactive":
            said = f"what the session recorded is in {args.out}: session.json, signals.csv, recording.html"
        print(f"kdhd-drake: interrupted; {said}", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
