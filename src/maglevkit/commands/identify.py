"""``maglev identify``: fit rig parameters to a logged run; write the fitted rig file.

The log is ``maglev run --out``'s CSV or any CSV with ``time`` (s), ``reading`` (m) and
``command`` (A) columns, made on the rig of ``--rig`` (its calibration and command
conversion are the run's). The fit and its standard errors: :mod:`maglevkit.ident`.
Bad input is one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse

from maglevkit.commands.options import output_path


def add_parser(subparsers) -> None:
    """Register ``maglev identify``."""
    p = subparsers.add_parser(
        "identify",
        help="fit rig parameters to a logged run and write the fitted rig file",
        description="Fit the rig parameters named by --fit to a logged run (grey-box: the rig "
        "model replayed open loop with the logged commands over short segments, each from "
        "its own fitted initial state; scipy.optimize.least_squares). Print each value "
        "with its standard error and write the starting rig with the fitted values.",
    )
    p.add_argument("--log", required=True, metavar="RUN.csv",
                   help="the run log: maglev run --out, or a CSV with time (s), reading (m) "
                   "and command (A) columns")
    p.add_argument("--rig", metavar="START.toml",
                   help="the rig the run was made with, and the starting values "
                   "(default: the paper's)")
    p.add_argument("--fit", required=True, metavar="KEY,KEY,...",
                   help="dotted rig parameters to fit, e.g. force.k,coil.inductance")
    p.add_argument("--out", required=True, metavar="FITTED.toml", help="the fitted rig file")
    p.add_argument("--segment", default="0.05", metavar="S",
                   help="length of each replayed segment, s (default 0.05)")
    p.add_argument("--from", dest="start", metavar="S",
                   help="use the log from S s on (default: the rig's control start)")
    p.add_argument("--to", dest="stop", metavar="S", help="use the log up to S s (default: end)")
    p.set_defaults(func=run)


def _seconds(option: str, text: str | None) -> float | None:
    # lazy: CLI start-up time (NumPy)
    from maglevkit.validate import parse_number

    return None if text is None else parse_number(option, text)


def run(args: argparse.Namespace) -> int:
    """Read, fit, print, write."""
    # lazy: CLI start-up time
    from maglevkit.experiments.catalog import load_rig
    from maglevkit.ident import fit_log, load_log
    from maglevkit.validate import parse_number

    out = output_path("--out", args.out, "file")
    rig = load_rig(args.rig)
    keys = tuple(k.strip() for k in args.fit.split(",") if k.strip())
    log = load_log(args.log)
    fit = fit_log(
        log,
        rig,
        keys,
        segment=parse_number("--segment", args.segment),
        start=_seconds("--from", args.start),
        stop=_seconds("--to", args.stop),
    )
    path = fit.rig.to_toml(out)
    print(
        f"log {args.log}: {fit.samples} readings in {fit.segments} segments of "
        f"{fit.segment_time:g} s; residual rms {fit.residual_rms * 1e6:.3g} um"
    )
    width = max(len("parameter"), *(len(k) for k in fit.keys))
    print(f"{'parameter':<{width}}  {'start':>12}  {'fitted':>12}  {'std. error':>10}  unit")
    for key, s, v, e, unit in zip(fit.keys, fit.start, fit.value, fit.stderr, fit.units(),
                                  strict=True):
        print(f"{key:<{width}}  {s:>12.6g}  {v:>12.6g}  {e:>10.3g}  {unit}")
    for a, b, r in fit.strongly_correlated():
        print(f"note: {a} and {b} correlate at {r:+.3f}: this log hardly tells them apart; "
              "fix one of them, or log a run that moves them differently")
    print(f"wrote {path}")
    return 0
