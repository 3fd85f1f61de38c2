"""`p2p plot-horizons`."""

from __future__ import annotations

import argparse

from p2p_tamp.cli.common import EXIT_OK, emit


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    ph = sub.add_parser("plot-horizons")
    ph.add_argument(
        "reports", nargs="+", help="checkpoint directories (their eval.json) or report files"
    )
    ph.add_argument("--out", required=True, help="PNG file to write")
    ph.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ph.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from collections import Counter

    from p2p_tamp.evaluation.horizon_plot import plot_horizons, read_report

    labelled = [read_report(path) for path in args.reports]
    twice = [label for label, n in Counter(label for label, _ in labelled).items() if n > 1]
    if twice:
        raise ValueError(f"reports share a label (checkpoint directory name): {', '.join(twice)}")
    reports = dict(labelled)
    out = plot_horizons(reports, args.out)
    emit(
        args,
        {"status": "ok", "picture": str(out), "models": list(reports)},
        f"wrote {out} ({', '.join(reports)})",
    )
    return EXIT_OK
