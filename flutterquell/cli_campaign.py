"""The ``envelope`` and ``campaign`` subcommands (added to the main parser by :func:`add_parsers`).

Exit codes as the rest of the command line: 0 done, 1 a check failed after writing every
result (a campaign sample failed its criterion; an envelope point where a law does harm,
:mod:`harness.do_no_harm`, or a design point whose envelope state disagrees with SIL), 2 bad
input (grid, spec, folder, unreachable scheduler), 3 analysis failed (for
``campaign``: some sample could not be evaluated, summary written all the same),
130 interrupted (the finished samples are kept; rerun the same command to resume).

Both rewrite the folder's report when there is one (:func:`flutterquell.report.write.refresh`).
"""
from __future__ import annotations

import json
import sys


def _cmd_envelope(args) -> int:
    from flutterquell.harness import envelope
    try:
        res = envelope.run(args.dir, args.lam, args.temperature, scheduler=args.scheduler,
                           progress=not args.json)
    except KeyboardInterrupt:
        print("interrupted: nothing written", file=sys.stderr)
        return 130
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        print(envelope.format_table(res))
        print(f"written to {args.dir}/{envelope.DIRNAME}/{envelope.FILENAME}")
    _refresh_report(args.dir, args.json)
    bad = envelope.failed(res)
    for b in bad:
        print(f"not passed: envelope: {b}", file=sys.stderr)
    return 1 if bad else 0


def _refresh_report(folder, quiet: bool) -> None:
    """Rewrite the folder's report, if it has one, with the results just written (it reads only
    the run folder, so this is deterministic; a stale report beside new results would show
    verdicts the folder no longer holds)."""
    from flutterquell.report.write import refresh
    refresh(folder, out=(lambda m: print(m, file=sys.stderr)) if quiet else print)


def _cmd_campaign(args) -> int:
    from flutterquell.harness.campaign import runner as campaign
    if args.replay is not None:
        row = campaign.replay(args.dir, args.replay, args.seed, args.spec)
        print(json.dumps({k: row[k] for k in ("id", "passed", "verdicts", "score", "error")}
                         | ({"matches_stored": row["matches_stored"]} if "matches_stored" in row else {})))
        print(f"histories written to {args.dir}/{campaign.DIRNAME}/replay-{args.replay}/histories.npz")
        if row.get("error") is not None:
            print(f"error: campaign: sample {args.replay} could not be evaluated: {row['error']}", file=sys.stderr)
            return 3
        return 0 if row["passed"] else 1
    if args.samples is None:
        raise campaign.CampaignError("--samples: required (give N, or --replay ID)")
    try:
        s = campaign.run(args.dir, args.samples, 0 if args.seed is None else args.seed, args.spec,
                         scheduler=args.scheduler)
    except KeyboardInterrupt:
        print(f"interrupted: finished samples are kept in {args.dir}/{campaign.DIRNAME}/{campaign.SAMPLES}; "
              "rerun the same command to resume", file=sys.stderr)
        return 130
    print(campaign.format_summary(s))
    print(f"written to {args.dir}/{campaign.DIRNAME}/{campaign.SUMMARY}")
    _refresh_report(args.dir, False)
    if s.get("errors"):
        print(f"error: campaign: {s['errors']} of {s['samples']} samples could not be evaluated (their 'error' "
              f"is in {args.dir}/{campaign.DIRNAME}/{campaign.SAMPLES}); the failure probability is over the "
              f"other {s['evaluated']}", file=sys.stderr)
        return 3
    return 1 if s["failures"] else 0


def _positive_int(text: str) -> int:
    import argparse
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {v}")
    return v


def add_parsers(sub) -> None:
    """Add ``envelope`` and ``campaign`` to the subparsers ``sub`` of the main parser."""
    s = sub.add_parser("envelope", help="flight envelope of DIR's firmware over lambda x temperature "
                                        "(DIR/envelope/envelope.json)")
    s.add_argument("dir", help="design folder (design.json + firmware/)")
    s.add_argument("--lambda", dest="lam", default=None, metavar="LO:HI:N",
                   help="lambda grid (default 0.5..2 x the design lambda, 9 points)")
    s.add_argument("--temperature", default=None, metavar="LO:HI:N",
                   help="temperature amplitude grid, K (default 0..1.5 x the case's, or x buckling "
                        "when unheated, 5 points); the design point is added to both grids")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler (tcp://host:8786); default a local cluster on this machine's cores")
    s.add_argument("--json", action="store_true", help="print envelope.json")
    s.set_defaults(func=_cmd_envelope)
    s = sub.add_parser("campaign", help="Monte-Carlo robustness campaign of DIR's fixed firmware on Dask "
                                        "(DIR/campaign/)")
    s.add_argument("dir", help="design folder (design.json + firmware/)")
    s.add_argument("--samples", type=_positive_int, default=None, metavar="N", help="number of samples")
    s.add_argument("--seed", type=int, default=None, help="campaign seed (default 0)")
    s.add_argument("--spec", default=None, metavar="FILE", help="TOML spec of the tolerances and the operating box")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler (tcp://host:8786); default a local cluster on this machine's cores")
    s.add_argument("--replay", type=int, default=None, metavar="ID",
                   help="rerun sample ID here and write its histories (DIR/campaign/replay-ID/)")
    s.set_defaults(func=_cmd_campaign)
