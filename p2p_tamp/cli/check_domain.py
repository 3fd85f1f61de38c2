"""`p2p check-domain`."""

from __future__ import annotations

import argparse

from p2p_tamp.cli.common import EXIT_OK, emit


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    check = sub.add_parser("check-domain")
    check.add_argument("domain")
    check.add_argument("problem", nargs="?")
    check.add_argument("--json", action="store_true", help="one JSON object on stdout")
    check.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.symbolic.summary import summarize

    summary = summarize(args.domain, args.problem)
    lines = [f"domain {summary.domain}: ok"]
    lines.append("types: " + ", ".join(f"{t} < {p}" if p else t for t, p in summary.types.items()))
    lines.append("predicates:")
    lines += [f"  {name}({', '.join(params)})" for name, params in summary.predicates.items()]
    lines.append("actions:")
    lines += [f"  {name}({', '.join(params)})" for name, params in summary.actions.items()]
    if summary.bindings is not None:
        lines.append("bindings:")
        lines += [f"  {name} -> {text}" for name, text in summary.bindings.items()]
    else:
        lines.append("bindings: none (no .bindings.toml beside the domain)")
    if summary.problem is not None:
        p = summary.problem
        lines.append(
            f"problem {p['name']}: ok, {len(p['objects'])} objects, {len(p['init'])} init facts"
        )
        lines.append("  goal: " + " ∧ ".join(p["goal"]))
    emit(args, {"status": "ok", **summary.to_dict()}, "\n".join(lines))
    return EXIT_OK
