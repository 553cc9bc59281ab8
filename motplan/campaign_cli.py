"""``motplan campaign SPEC``: the command line of :mod:`motplan.campaign` (its parser and
the command: exit codes, the resume hint on an interruption, the statistics printed)."""
from __future__ import annotations

import re
import sys
from pathlib import Path

from .campaign import execute_campaign
from .campaign_spec import load_campaign
from .errors import UserError


def add_parser(subparsers):
    """Register ``motplan campaign`` on the CLI's sub-parsers."""
    p = subparsers.add_parser(
        "campaign", help="many runs (scenarios x algorithm variants x seeds) on Dask, with "
        "statistics",
        description="Run every (scenario, variant, seed) of a campaign spec as an ordinary run "
        "folder under the campaign folder, on a Dask LocalCluster (one worker per core) or an "
        "existing Dask cluster, then write statistics.md, statistics.json and figures/ "
        "(median and IQR of hypervolume, IGD, SSM, RNI, picked objectives, evaluations and "
        "times; Mann-Whitney U tests and Vargha-Delaney A12 between variants). Running the "
        "same command again resumes: finished runs are kept, unfinished ones continue from "
        "their checkpoints.",
        epilog="Spec keys: name, description, scenarios, seeds | n_seeds, refine, [[variants]] "
        "(name, algorithm, parameter overrides), [dask] (workers, threads_per_worker, retries, "
        "tail_threads), [statistics] (attainment); see examples/campaign_paper.toml.")
    p.add_argument("spec", help="campaign spec (TOML)")
    p.add_argument("--out", help="campaign folder (default: campaigns/<name>); an existing "
                   "campaign folder is resumed")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="address of an existing Dask scheduler (e.g. tcp://host:8786); its "
                   "workers must see the campaign folder at the same path")
    p.add_argument("--workers", type=int, metavar="N",
                   help="LocalCluster worker processes (default: the spec's dask.workers, "
                   "else the cores)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=cmd_campaign)
    return p


class _Stopped(Exception):
    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


def cmd_campaign(args) -> int:
    """``motplan campaign``: 0 when every run finished and the statistics were written,
    1 when a run failed, 2 on bad input, 128 + signal when interrupted."""
    import signal
    if args.workers is not None and args.workers < 1:
        raise UserError(None, "--workers", f"must be >= 1, got {args.workers}")
    campaign = load_campaign(args.spec)
    out = Path(args.out) if args.out else Path("campaigns") / re.sub(r"[^A-Za-z0-9_.-]", "-",
                                                                     campaign.name)
    echo = None if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True))

    def stop(signum, frame):
        raise _Stopped(signum)

    old = signal.signal(signal.SIGTERM, stop)
    try:
        res = execute_campaign(campaign, out, scheduler=args.scheduler, workers=args.workers,
                               echo=echo)
    except (KeyboardInterrupt, _Stopped) as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"motplan: campaign interrupted; run the same command again to resume "
              f"(finished runs are kept, unfinished ones continue from their checkpoints): "
              f"motplan campaign {args.spec} --out {out}", file=sys.stderr)
        return 128 + int(signum)
    finally:
        signal.signal(signal.SIGTERM, old)
    if res["failed"]:
        for rid, msg in res["failed"].items():
            print(f"motplan: run {rid} failed: {msg}", file=sys.stderr)
        print(f"motplan: {len(res['failed'])} of {len(res['runs'])} runs failed; no statistics "
              "written (fix the cause and run the same command again)", file=sys.stderr)
        return 1
    print((out / "statistics.md").read_text())
    print(f"campaign folder: {out}  ({len(res['runs'])} runs, {res['time']:.1f} s in all)")
    for f in res["files"][2:]:
        print(f"figure: {f}")
    return 0
