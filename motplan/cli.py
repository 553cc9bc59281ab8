"""The ``motplan`` command line.

    motplan run [SCENARIO]        plan: NSGA-II and MODE, fuzzy pick, IPOPT refinement
    motplan codegen [SCENARIO]    write the generated C, header and library for linking
    motplan compare RUN_DIR       pure evolutionary against refined, one table
    motplan plot RUN_DIR          (re)draw the figures of a run folder
    motplan export RUN_DIR        the chosen trajectory at a controller rate: CSV, ROS 2 YAML or bag
    motplan verify RUN_DIR        re-check every pick densely with the numpy path
    motplan report RUN_DIR        write report.html: the fronts, interactive, offline
    motplan refine RUN_DIR --member ALG:K   refine one front member into the run folder
    motplan campaign SPEC         many runs (scenarios x algorithms x seeds) on Dask, with statistics

Exit codes: 0 success; 1 a check failed (verify found a problem, export refused a motion
that fails the dense check) or the
environment failed (the C compiler, or a compile cache that other users could write:
one line naming it); 2 bad input (one line on stderr naming the file, the key and the
reason; nothing written; a damaged or obsolete checkpoint is bad input too).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from evolution.names import ALGORITHMS

from . import __version__
from .errors import UserError
from .profiles import PROFILES
from .progress import Progress  # noqa: F401  (motplan.cli.Progress, as before)

EPILOG = """Scenario files are TOML (see examples/ and examples/README.md); without one,
the paper's PUMA 560 task is used. Units are SI (m, kg, s, rad)."""


def _number(kind, low, strict: bool = False, note: str = ""):
    """An argparse ``type``: a ``kind`` (int or float) ``>= low`` (``> low`` if
    ``strict``), finite. argparse reports a bad value through the subcommand's parser:
    its usage, then ``motplan <command>: error: argument --x: <reason>``, exit code 2."""
    def parse(text):
        v = kind(text)  # ValueError: argparse says "invalid int value: 'x'"
        if not math.isfinite(v) or (v <= low if strict else v < low):
            raise argparse.ArgumentTypeError(f"must be {'>' if strict else '>='} {low:g}{note}, "
                                             f"got {text}")
        return v
    parse.__name__ = kind.__name__
    return parse


def _default_out(name: str, seed: int) -> Path:
    """``runs/<name>-seed<N>``, or if that exists the first free ``runs/<name>-seed<N>-K``
    (K = 2, 3, ...), named on stderr so that a re-run's folder is not a surprise."""
    base = Path("runs") / f"{name}-seed{seed}"
    out, k = base, 2
    while out.exists():
        out = base.with_name(f"{base.name}-{k}")
        k += 1
    if out != base:
        print(f"motplan: note: {base} exists; writing this run to {out} (--out names the "
              f"folder)", file=sys.stderr)
    return out


def progress_mode(stream, quiet: bool):
    """The progress output (:class:`motplan.progress.Progress`): nothing with --quiet,
    bars on a terminal, plain lines every few seconds on a file or a pipe."""
    if quiet:
        return None
    try:
        return "bar" if stream.isatty() else "lines"
    except (AttributeError, ValueError):  # closed or not a file
        return None


def cmd_run(args) -> int:
    from .checkpoints import CheckpointUnreadable, Interrupted, has_checkpoint, read_checkpoint
    from .runner import RunOptions, execute_run
    from .scenario import load_scenario, scenario_from_dict
    ck = {}
    if args.resume:
        run_dir = Path(args.resume)
        if args.scenario:
            raise UserError(args.scenario, None, "give either a scenario or --resume RUN_DIR")
        if args.profile:
            raise UserError(None, "--profile", "a resumed run keeps the profile it was started "
                            "with (recorded in its checkpoint)")
        if not has_checkpoint(run_dir):
            if (run_dir / "result.json").exists():
                _load_result(run_dir)
                print(f"{run_dir}: the run is already complete")
                return 0
            raise UserError(str(run_dir), None, "no checkpoint to resume from")
        try:  # data only (evolution.checkpoint): a pickle is refused, never read
            ck = read_checkpoint(run_dir)
        except CheckpointUnreadable as exc:
            raise UserError(str(exc.path), None, exc.reason) from None
        sc = scenario_from_dict(ck["raw"], ck["source"])
        o = ck["options"]
        algs, seed, do_refine, out = tuple(o["algorithms"]), o["seed"], o["refine"], run_dir
        args.no_plots = args.no_plots or not o.get("plots", True)
        if args.refine_threads is None:
            args.refine_threads = o.get("refine_threads", 1)
    else:
        sc = load_scenario(args.scenario, profile=args.profile)
        sc.preflight()  # what no motion can fix: one line and exit 2 before any search
        algs = sc.algorithms.run
        if args.algorithm:
            algs = tuple(ALGORITHMS) if args.algorithm == "both" else (args.algorithm,)
        seed = sc.seed if args.seed is None else args.seed
        out = Path(args.out) if args.out else _default_out(sc.name, seed)
        if out.exists() and not out.is_dir():
            raise UserError(str(out), "--out", "exists and is not a folder")
        if out.exists() and any(out.iterdir()):
            raise UserError(str(out), "--out", "folder exists and is not empty (choose another, "
                            "or --resume it)")
        do_refine = sc.refine.enabled if args.refine is None else args.refine
    budgets = {a: sc.algorithms.params(a).n_gen for a in algs}
    prog = Progress(progress_mode(sys.stderr, args.quiet), budgets)
    opts = RunOptions(algorithms=algs, refine=do_refine, seed=seed, progress=prog,
                      straight_fraction=sc.algorithms.straight_fraction,
                      plots=not args.no_plots, refine_threads=args.refine_threads or 1)
    t0 = time.perf_counter()
    try:
        result = execute_run(sc, out, opts, resume=bool(args.resume), plots=not args.no_plots,
                             checkpoint_every=args.checkpoint_every)
    except CheckpointUnreadable as exc:  # e.g. written for another problem
        raise UserError(str(exc.path), None, exc.reason) from None
    except Interrupted as exc:
        prog.done()
        print(f"motplan: {exc}", file=sys.stderr)
        return exc.exit_code
    finally:
        prog.done()  # the bars closed before any message (done twice is harmless)
    t_report = None
    if not args.no_report:
        from .report import write_report
        t1 = time.perf_counter()
        write_report(out)
        t_report = time.perf_counter() - t1
    from .summary import summary_markdown, verdict_lines
    print(summary_markdown(result))
    for line in verdict_lines(result):
        print(line)
    rest = "writing the folder" + ("" if args.no_plots else " and drawing the figures")
    if t_report is not None:
        rest += f"; report.html in {t_report:.1f} s"
    print(f"run folder: {out}  ({time.perf_counter() - t0:.1f} s in all: the run "
          f"{result.time_total:.1f} s, then {rest})")
    return 0


def _load_result(run_dir):
    """The :class:`~motplan.record.RunRecord` of a run folder
    (:func:`motplan.record.load_run`), or a UserError saying what is wrong with it."""
    from .record import RunFolderError, load_run
    try:
        return load_run(run_dir)
    except RunFolderError as exc:
        raise UserError(exc.file, exc.key, exc.reason) from None


def cmd_compare(args) -> int:
    from .compare import compare_rows, front_table, markdown_table
    record = _load_result(args.run_dir)  # its content checked: a malformed record is refused
    print(markdown_table(compare_rows(record.algorithms, record.constraints)))
    if record.polish is not None:
        print("\nPure evolutionary against polished front (hypervolume on the run's "
              "normalisation):\n")
        print(front_table(record.polish))
    return 0


def cmd_plot(args) -> int:
    if args.solution is not None and not args.animate:
        args.parser.error("--solution needs --animate")
    record = _load_result(args.run_dir)
    if args.animate and args.solution is not None:
        from .animate import solution_names
        names = solution_names(record)
        if args.solution not in names:
            raise UserError(record.where, "--solution", f"{args.solution!r} is not in this run "
                            f"(it has: {', '.join(names)})")
    if args.animate:  # the animation alone: the other figures are drawn already
        from .animate import animate_run
        print(animate_run(Path(args.run_dir), args.solution))
        return 0
    from .plots import make_figures
    for p in make_figures(Path(args.run_dir)):
        print(p)
    return 0


def cmd_export(args) -> int:
    if args.format != "rosbag":
        for flag, v in (("--topic", args.topic), ("--storage", args.storage)):
            if v is not None:
                raise UserError(None, flag, f"only a bag has one (--format rosbag, not {args.format})")
    elif args.topic is not None:
        from .ros import topic_problem
        problem = topic_problem(args.topic)
        if problem:
            raise UserError(None, "--topic", problem)
    data = _load_result(args.run_dir)
    from .export import export_trajectory
    if args.member is not None:
        if args.algorithm:
            raise UserError(None, "--member", "give either --member or --algorithm")
        from .members import load_member
        load_member(args.run_dir, args.member)  # a bad ALG:K: exit 2, nothing written
    if args.algorithm and args.algorithm not in data.algorithms:
        raise UserError(data.where, "--algorithm", f"{args.algorithm!r} is not in this run "
                        f"({', '.join(data.algorithms)})")
    try:
        _refuse_unverified(data, args)
        ex = export_trajectory(Path(args.run_dir), args.out, args.algorithm, args.which, args.rate,
                               member=args.member, format=args.format, digits=args.digits,
                               topic=args.topic, storage=args.storage or "sqlite3")
    except ValueError as exc:
        raise UserError(None, None, str(exc)) from None
    # what was exported and why, in one line (the selection's own words)
    print(f"motplan: exporting {ex.label} ({ex.why})", file=sys.stderr)
    print(ex.path)
    return 0


def _digits(text):
    """An argparse ``type``: significant digits, a whole number from 1 to 17."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number from 1 to 17, got {text}") from None
    if not 1 <= v <= 17:
        raise argparse.ArgumentTypeError(f"must be a whole number from 1 to 17, got {text}")
    return v


class NotVerified(Exception):
    """The motion to export fails the dense verification (exit code 1)."""


def _refuse_unverified(data, args) -> None:
    """Export only a motion that passes ``motplan verify``'s dense check, unless --force."""
    from .export import select_member, select_solution
    from .verify import check_solution
    sel = select_member(data, args.member, args.which) if args.member is not None else \
        select_solution(data, args.algorithm, args.which)
    rep = check_solution(data.task, sel.trajectory, sel.f, sel.g_cert)
    if rep["violations"] and not args.force:
        v = max(rep["violations"], key=lambda v: v["value"])
        more = f" (and {len(rep['violations']) - 1} more)" if len(rep["violations"]) > 1 else ""
        raise NotVerified(f"{args.run_dir}: {sel.algorithm} {sel.which}: {v['name']} exceeds its "
                          f"limit by {v['value']:+.4g} at t = {v['time']:.4f} s{more}; not "
                          f"exported (--force exports it anyway)")


def cmd_report(args) -> int:
    _load_result(args.run_dir)
    from .report import write_report
    t0 = time.perf_counter()
    path = write_report(Path(args.run_dir))
    print(f"{path}  ({path.stat().st_size / 1e6:.1f} MB in {time.perf_counter() - t0:.1f} s; "
          f"open it in a browser, no network needed)")
    return 0


def cmd_refine(args) -> int:
    from .members import load_member, refine_member
    load_member(args.run_dir, args.member)  # a bad run folder or ALG:K: exit 2 before any work
    j, e = refine_member(Path(args.run_dir), args.member, args.scalarisation,
                         args.refine_threads or 1)
    r = e.refinement
    print(f"{e.member}: {r.reason} ({r.status}, {r.iterations} iterations, {r.time:.1f} s)")
    print(f"  {e.objective} scalarisation {r.objective_before:.6g} -> "
          f"{r.objective_after:.6g}; recorded as member_refinements[{j}]")
    if r.accepted:
        print(f"  refined objectives z1..z6: {', '.join(f'{v:.5g}' for v in r.f)}")
        print(f"  export it: motplan export {args.run_dir} --member {e.member}")
    if (Path(args.run_dir) / "report.html").exists():
        from .report import write_report
        write_report(Path(args.run_dir))
    return 0


def cmd_verify(args) -> int:
    _load_result(args.run_dir)
    from .verify import format_report, verify_run
    report = verify_run(Path(args.run_dir), factor=args.factor)
    print(format_report(report))
    return 0 if report["ok"] else 1


def cmd_codegen(args) -> int:
    from .codegen_cmd import write_codegen
    from .scenario import load_scenario
    sc = load_scenario(args.scenario)
    for p in write_codegen(sc, Path(args.out), force=args.force):
        print(p)
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="motplan", description="Multi-objective trajectory planning for serial robot "
        "arms of any number of revolute joints (a URDF or a DH table): time, energy, "
        "obstacle penalty, jerk, acceleration and manipulability, under joint, torque and "
        "grasp-force limits.", epilog=EPILOG)
    ap.add_argument("--version", action="version", version=f"motplan {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    p = sub.add_parser("run", help="plan a motion (NSGA-II and MODE, fuzzy pick, refinement)",
                       description="Run the evolutionary search (NSGA-II and MODE, by default "
                       "until their fronts stop improving), pick one trajectory per algorithm "
                       "by the fuzzy average membership (eq. 29), refine each pick with IPOPT, "
                       "polish a representative set of the front and the shortest motion, and "
                       "write a run folder: result.json, samples.npz, summary.md and figures/.",
                       epilog=EPILOG)
    p.add_argument("scenario", nargs="?", help="scenario TOML (default: the paper's PUMA 560 task)")
    p.add_argument("--algorithm", choices=(*ALGORITHMS, "both"),
                   help="which algorithm(s) to run (default: the scenario's, normally both)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--refine", dest="refine", action="store_true", default=None,
                   help="refine each pick with IPOPT (default)")
    g.add_argument("--no-refine", dest="refine", action="store_false",
                   help="report the evolutionary picks only")
    p.add_argument("--seed", type=_number(int, 0), help="random seed (default: the scenario's, 1)")
    p.add_argument("--profile", choices=tuple(PROFILES),
                   help="algorithm settings, stop rule and polishing: 'default' (chosen by "
                   "measurement: the best front per second) or 'paper' (the paper's section-5 "
                   "setup, to reproduce Tables IV-VI); keys the scenario sets still override "
                   "it (default: the scenario's algorithms.profile, else 'default')")
    p.add_argument("--out", help="run folder to write (default: runs/<name>-seed<N>; if that "
                   "exists, the first free runs/<name>-seed<N>-2, -3, ..., named in a note on "
                   "stderr)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress output (by default on stderr: a bar per algorithm on a "
                   "terminal, else a plain line every few seconds and at each algorithm's end; "
                   "and the stage lines)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--no-report", action="store_true",
                   help="skip report.html (the interactive report, motplan report)")
    p.add_argument("--resume", metavar="RUN_DIR",
                   help="continue an interrupted run from its checkpoint (same result as an "
                   "uninterrupted run)")
    p.add_argument("--checkpoint-every", type=_number(int, 0, note=" (0 disables checkpoints)"),
                   metavar="K",
                   help="checkpoint every K generations (default: automatic, <= 2%% overhead; "
                   "0 disables)")
    p.add_argument("--refine-threads", type=_number(int, 1), metavar="N",
                   help="threads of each refinement's NLP evaluations (default 1; the same "
                   "result with any N; measured on 2 cores: a one-algorithm run about 1.3x "
                   "faster with 2)")
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("codegen", help="write generated C, header and compiled library",
                       description="Write the scenario's compiled model as C sources, a header "
                       "and a shared library into a folder you can link into a C or C++ "
                       "program, with an example program; files and symbols are named after "
                       "the scenario (<name>.c, <name>_trajectory, ...), so that several "
                       "models link into one program. The folder's README names every "
                       "function's inputs and outputs and how to build and run the example.")
    p.add_argument("scenario", nargs="?", help="scenario TOML (default: the paper task)")
    p.add_argument("--out", required=True, help="folder to write (new or empty)")
    p.add_argument("--force", action="store_true",
                   help="write into a folder that is not empty, replacing the files of the "
                   "same names (other files are left alone)")
    p.set_defaults(func=cmd_codegen)
    p = sub.add_parser("compare", help="evolutionary picks against their refinements",
                       description="Tabulate, for each algorithm's pick and its refinement, the "
                       "six objectives, the largest normalised constraint, mu_avg on the "
                       "evolutionary front's ranges, dominance, and time.")
    p.add_argument("run_dir")
    p.set_defaults(func=cmd_compare)
    p = sub.add_parser("plot", help="draw the figures of a run folder into RUN_DIR/figures",
                       description="(Re)draw the figures of a run folder into RUN_DIR/figures: "
                       "tool path, joint motions and clearances of every pick and refinement, "
                       "fronts, picks, grasp forces, convergence; with --animate instead only "
                       "a GIF of the arm along one motion (1280 x 720 px, 20 frames per second "
                       "of motion time; a 15 s motion takes a few seconds to draw, so "
                       "`motplan run` does not).")
    p.add_argument("run_dir")
    p.add_argument("--animate", action="store_true",
                   help="write only figures/animation_<alg>_<which>.gif (the other figures "
                   "are left as they are)")
    p.add_argument("--solution", metavar="NAME",
                   help="the motion to animate, ALG:WHICH, e.g. nsga2:pick or mode:refined "
                   "(default: feasible first, then the highest mu_avg)")
    p.set_defaults(func=cmd_plot, parser=p)
    p = sub.add_parser("export", help="the chosen trajectory sampled at a controller rate "
                       "(CSV, ROS 2 JointTrajectory YAML or bag)",
                       description="Write the chosen motion, rebuilt from its NURBS record, at "
                       "the controller's ticks k / RATE (uniform; the last row is the final "
                       "rest state at the goal, at the first tick at or after the duration). "
                       "--format csv: t, q1..qn, qd1..qdn, qdd1..qddn for the robot's n joints "
                       "(s, rad, rad/s, rad/s^2). --format ros: a ROS 2 "
                       "trajectory_msgs/msg/JointTrajectory as YAML, with the robot's joint "
                       "names and the joint torques (N m) as efforts. --format rosbag: that "
                       "message in a ROS 2 bag folder. A motion that "
                       "fails motplan verify's dense check is refused (exit code 1, naming "
                       "the constraint and the time) unless --force. Says on stderr what it "
                       "exports and why.")
    p.add_argument("run_dir")
    p.add_argument("--algorithm", help="nsga2 or mode (default: the higher mu_avg)")
    p.add_argument("--which", choices=("refined", "pick"), default="refined",
                   help="the refined trajectory (default; falls back to the pick) or the pick")
    p.add_argument("--format", choices=("csv", "ros", "rosbag"), default="csv",
                   help="csv (default), ros (JointTrajectory YAML) or rosbag (a ROS 2 bag "
                   "folder holding that message)")
    p.add_argument("--rate", type=_number(float, 0, strict=True), default=None,
                   help="samples per second (default 1000 for csv, 100 for ros and rosbag)")
    p.add_argument("--digits", type=_digits, default=17, metavar="N",
                   help="significant digits of the numbers, 1 to 17 (default 17: each "
                   "number reads back as the same float64)")
    p.add_argument("--topic", help="the bag's topic (--format rosbag; default /joint_trajectory)")
    p.add_argument("--storage", choices=("sqlite3", "mcap"), default=None,
                   help="the bag's storage (--format rosbag): sqlite3 (default; read by "
                   "Humble and Jazzy as installed) or mcap (Jazzy's default)")
    p.add_argument("--member", metavar="ALG:K",
                   help="export front member K of algorithm ALG (or polish:J, a polished "
                   "motion), as the report lists them: its refinement (motplan refine "
                   "--member) if one was accepted, else the member (--which pick: the "
                   "member itself)")
    p.add_argument("--out", help="the file (a folder for rosbag; default: RUN_DIR/"
                   "trajectory_<alg>_<which>.csv, .yaml, or _bag)")
    p.add_argument("--force", action="store_true",
                   help="export even a motion that fails the dense verification (motplan "
                   "verify); without it such a motion is refused with exit code 1")
    p.set_defaults(func=cmd_export)
    p = sub.add_parser("report", help="write RUN_DIR/report.html, the interactive report",
                       description="Write report.html into the run folder: one self-contained "
                       "page (plotly.js embedded, no network request) with the fronts in "
                       "parallel coordinates (brush any axis to filter), a sortable table of "
                       "the members, and for a chosen member its joint motion against the "
                       "limits, tool path among the obstacles, clearance and finger forces, "
                       "with the commands that refine or export it. motplan run writes it "
                       "too (unless --no-report).")
    p.add_argument("run_dir")
    p.set_defaults(func=cmd_report)
    p = sub.add_parser("refine", help="refine one front member into the run folder",
                       description="Refine front member ALG:K (as the report lists them) with "
                       "IPOPT under the guarantees of the pick's refinement: the run's "
                       "refinement options, certified feasible at every instant, accepted "
                       "only if not worse on the scalarisation it minimises. Recorded in "
                       "result.json (member_refinements), re-checked by motplan verify, "
                       "exported by motplan export --member ALG:K.")
    p.add_argument("run_dir")
    p.add_argument("--member", required=True, metavar="ALG:K",
                   help="the front member: ALG an algorithm of the run and K its index in "
                   "that algorithm's front (or polish:J, a polished motion)")
    p.add_argument("--scalarisation", choices=("member", "pick"), default="member",
                   help="'member' (default): Chebyshev at the member's own place (unit "
                   "weights, the member as reference point: every objective at least as "
                   "good, as the front polishing does); 'pick': the pick's scalarisation "
                   "(the scenario's [refine] objective, by default 1 - mu_avg)")
    p.add_argument("--refine-threads", type=_number(int, 1), metavar="N",
                   help="threads of the NLP evaluations (default 1; the same result with any N)")
    p.set_defaults(func=cmd_refine)
    p = sub.add_parser("verify", help="re-check every pick densely with the numpy path",
                       description="Re-evaluate every reported trajectory at FACTOR times the "
                       "optimisation's samples with an independent numpy implementation and "
                       "report each constraint's worst value and where it occurs. Exit code 1 "
                       "if any constraint is violated anywhere.")
    p.add_argument("run_dir")
    p.add_argument("--factor", type=_number(int, 1), default=20,
                   help="density: FACTOR x the search's intervals per knot span, + 1 samples "
                   "per span (default 20: 101 samples per span for 6 nodes), then a zoom on "
                   "each constraint's peak")
    p.set_defaults(func=cmd_verify)
    from .campaign_cli import add_parser as add_campaign_parser
    add_campaign_parser(sub)
    return ap


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)  # bad option values: the subcommand's usage (_number)
    try:
        return args.func(args)
    except UserError as exc:
        print(f"motplan: error: {exc}", file=sys.stderr)
        return 2
    except NotVerified as exc:
        print(f"motplan: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("motplan: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 — environment failures: one line, exit 1
        from symbolic.codegen import CompilerError, UnsafeCacheError
        if isinstance(exc, (CompilerError, UnsafeCacheError)):
            print(f"motplan: error: {exc}", file=sys.stderr)
            return 1
        raise


if __name__ == "__main__":
    sys.exit(main())
