"""`p2p evaluate`: the paper's experiments, one suite per command, executed in simulation, with
results.json, report.md and plots under --out (see `evaluation/suites.py` for the suites,
`evaluation/runner.py` for workers and resuming, `evaluation/report.py` for the outputs).

    p2p evaluate --suite packing --trials 100 --workers 2 --seed 0 --out runs/packing
    p2p evaluate --suite packing --trials 1 --objects 1 --limit-methods greedy oracle --out tiny
    p2p evaluate --suite horizon --trials 20 --out runs/horizon
    p2p evaluate --suite packing --trials 100 --out runs/packing --report-only   # no new trials

A killed run continues when the same command is given again (same --out): finished trials are
read from `<out>/trials.jsonl` and not run again. Ctrl-C or SIGTERM stops a run: no new trial
starts, the running ones finish (a second Ctrl-C abandons them), and the partial results and
report are written (exit status 130). `--report-only` writes them from `trials.jsonl` for any
folder, a killed run's included.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import re
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final

from p2p_tamp.cli.common import (
    EXIT_OK,
    add_judging_arguments,
    add_llm_arguments,
    emit,
    llm_settings,
    non_negative,
    non_negative_int,
    positive,
    positive_int,
)
from p2p_tamp.evaluation.suites import DEFAULT_TRIALS, NOISE_KERNELS, NOISE_MASKS, suite_names
from p2p_tamp.planner.methods import method_names
from p2p_tamp.proposers import proposer_names
from p2p_tamp.shipped import MODELS, models_name, test_problems

if TYPE_CHECKING:
    from p2p_tamp.evaluation.runner import PlannerSettings
    from p2p_tamp.evaluation.suites import TrialSpec

#: Seed of the horizon suite's trajectories for suite seed 0: that of the shipped evaluation's
#: 8-step trajectories (`p2p generate --horizon 8 --seed 2`; training used 0, validation 1).
HORIZON_DATA_SEED: Final = 2
HORIZON_STEPS: Final = 8
#: Exit status of a run stopped by Ctrl-C or SIGTERM (after writing its partial report).
EXIT_INTERRUPTED: Final = 130
#: The folder under --out where the workers share the symbolic planner's outcomes.
PLAN_CACHE: Final = "plan-cache"


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    ev = sub.add_parser("evaluate")
    ev.add_argument(
        "--suite",
        required=True,
        metavar="NAME",
        help="one of: " + ", ".join(suite_names()),
    )
    ev.add_argument(
        "--trials",
        type=positive_int,
        default=DEFAULT_TRIALS,
        help="trials (scenes) per cell; horizon: trajectories to generate",
    )
    ev.add_argument(
        "--workers", type=non_negative_int, default=2, help="worker processes (0: in this one)"
    )
    ev.add_argument(
        "--threads", type=non_negative_int, default=0, help="torch threads per worker (0: auto)"
    )
    ev.add_argument("--seed", type=int, default=0, help="suite seed (planner seeds per trial)")
    ev.add_argument("--out", required=True, help="run folder (results, report, plots, resume)")
    ev.add_argument(
        "--limit-methods", nargs="+", choices=method_names(), metavar="METHOD", help="only these"
    )
    ev.add_argument(
        "--objects", nargs="+", type=positive_int, metavar="N", help="only these object counts"
    )
    ev.add_argument(
        "--limit-proposers",
        nargs="+",
        choices=proposer_names(),
        metavar="PROPOSER",
        help="only these proposers (suites that compare them)",
    )
    ev.add_argument(
        "--mask-kernels",
        nargs="+",
        type=int,
        choices=NOISE_KERNELS,
        metavar="K",
        help=f"noise: only these mask kernels (of {', '.join(map(str, NOISE_KERNELS))})",
    )
    ev.add_argument(
        "--masks",
        nargs="+",
        choices=NOISE_MASKS,
        help="noise: only masks as given or only cleaned ones",
    )
    ev.add_argument(
        "--problems", help="catalogue folder (default: problems/test here, else the shipped one)"
    )
    ev.add_argument(
        "--domain",
        help="domain .pddl of the catalogue's problems (default: found beside or above each, "
        "else the shipped one)",
    )
    ev.add_argument(
        "--model-dir",
        default=str(MODELS),
        help="folder of the checkpoints (default: the shipped ones)",
    )
    ev.add_argument("--samples", type=positive_int, default=256, help="CEM samples K")
    ev.add_argument("--iterations", type=positive_int, default=4, help="CEM iterations I")
    ev.add_argument("--timeout", type=positive, default=120.0, help="seconds per plan")
    ev.add_argument(
        "--clearance",
        type=non_negative,
        default=None,
        help="gap (m) the optimiser keeps between predicted footprints (default: the planner's, "
        "4 mm)",
    )
    add_judging_arguments(ev)
    ev.add_argument(
        "--skeletons",
        type=positive_int,
        default=None,
        help="skeletons each proposer may offer the optimiser (default: the suite's; the "
        "planner's 4, except proposers: as many as the timeout allows; cells marked 'search', "
        "enumerate in retrieval, always search until the timeout)",
    )
    ev.add_argument(
        "--no-plan-cache",
        action="store_true",
        help=f"run the symbolic planner in every trial; by default the workers share its "
        f"outcomes through <out>/{PLAN_CACHE} (the methods of a scene mostly detect the same "
        "state, and the planner is deterministic), except in the proposers suite, which "
        "times planning",
    )
    ev.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run the trials on a Ray cluster instead of --workers: 'local' starts one on this "
        "machine, 'auto' joins RAY_ADDRESS's, or the head's host:port (needs the cluster extra)",
    )
    ev.add_argument(
        "--views",
        choices=("none", "failed"),
        default="none",
        help="failed: write each failed trial's interactive 3D plan page to <out>/views/ "
        "(linked from the report)",
    )
    ev.add_argument(
        "--report-only",
        action="store_true",
        help="write results.json, report.md and plots from the trials finished in --out "
        "(a run that was killed: a partial report) without running any",
    )
    add_llm_arguments(ev)
    ev.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ev.set_defaults(func=run)


def _command(args: argparse.Namespace) -> str:
    argv = getattr(args, "argv", None)
    return "p2p " + " ".join(argv if argv is not None else sys.argv[1:])


def _machine() -> dict[str, Any]:
    from p2p_tamp.evaluation.runner import source_commit

    info: dict[str, Any] = {
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
    }
    commit = source_commit()
    if commit:
        info["commit"] = commit
    return info


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")


def _threads(args: argparse.Namespace) -> int:
    if args.threads:
        return int(args.threads)
    return max(1, (os.cpu_count() or 2) // max(1, args.workers))


def _llm(args: argparse.Namespace) -> tuple[Any, str]:
    """(settings or None, note): the llm proposer runs only when an endpoint is configured."""
    from p2p_tamp.language.endpoint import EndpointNotConfigured

    try:
        return llm_settings(args), ""
    except EndpointNotConfigured as error:
        return None, f"llm proposer skipped, no endpoint configured: {error}"


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.evaluation.report import read_results, write_report
    from p2p_tamp.evaluation.runner import TRIALS_FILE
    from p2p_tamp.evaluation.suites import check_suite

    check_suite(args.suite)
    out = Path(args.out)
    if args.report_only and (args.suite == "horizon" or not (out / TRIALS_FILE).exists()):
        results = read_results(out)
        if results["suite"] != args.suite:
            raise ValueError(f"{out}: holds suite {results['suite']!r}, not {args.suite!r}")
        report, plots = write_report(results, out)
        emit(
            args,
            {"status": "ok", "report": str(report), "plots": [str(p) for p in plots]},
            f"wrote {report}" + "".join(f", {p}" for p in plots),
        )
        return EXIT_OK
    if args.suite == "horizon":
        return _run_horizon(args, out)
    return _run_trials(args, out)


def _nodes(records: Any) -> dict[str, int]:
    """Trials per Ray node, of the trials this run holds that ran on Ray."""
    from collections import Counter

    return dict(sorted(Counter(r.node for r in records if r.node).items()))


def _raise_interrupt(signum: int, frame: Any) -> None:
    """SIGTERM read as a Ctrl-C: the run stops the same way and writes its partial report."""
    raise KeyboardInterrupt


def planner_settings(args: argparse.Namespace, out: Path, llm: Any) -> PlannerSettings:
    """What every trial's planner shares, from the command line; the workers share the
    planner's outcomes through `<out>/PLAN_CACHE` unless the suite times planning or
    --no-plan-cache is given."""
    from p2p_tamp.evaluation.runner import PlannerSettings
    from p2p_tamp.evaluation.suites import SUITES, skeleton_budget

    cache = not args.no_plan_cache and SUITES.get(args.suite).cache_plans
    return PlannerSettings(
        model_dir=args.model_dir,
        samples=args.samples,
        iterations=args.iterations,
        timeout=args.timeout,
        llm=llm,
        skeletons=skeleton_budget(args.suite, args.skeletons),
        clearance=args.clearance,
        constraints=args.constraints,
        prefer=args.prefer,
        extents=args.extents,
        plan_cache=str(out / PLAN_CACHE) if cache else None,
        domain=args.domain,
        views=str(out / "views") if args.views == "failed" else None,
    )


def _run_trials(args: argparse.Namespace, out: Path) -> int:
    from p2p_tamp.evaluation.report import build_results, write_report, write_results
    from p2p_tamp.evaluation.runner import EXCEPTION, check_run_settings, run_trials
    from p2p_tamp.evaluation.suites import SuiteOptions, scenes_used, trial_specs

    start = time.perf_counter()
    machine = _machine()  # the code this run starts with (HEAD may move while it runs)
    notes = []
    llm, note = (None, "")
    if args.suite in ("proposers", "feasibility", "retrieval"):
        llm, note = _llm(args)
        if note:
            notes.append(note)
        else:  # which model and server answered
            from p2p_tamp.language.endpoint import describe_endpoint

            notes.append(describe_endpoint(llm))
    options = SuiteOptions(
        trials=args.trials,
        seed=args.seed,
        methods=tuple(args.limit_methods) if args.limit_methods else None,
        objects=tuple(args.objects) if args.objects else None,
        proposers=tuple(args.limit_proposers) if args.limit_proposers else None,
        llm=llm is not None,
        kernels=tuple(args.mask_kernels) if args.mask_kernels else None,
        masks=tuple(args.masks) if args.masks else None,
    )
    problems = args.problems if args.problems is not None else str(test_problems())
    specs = trial_specs(args.suite, options, problems, out)
    settings = planner_settings(args, out, llm)
    fingerprint = {
        "suite": args.suite,
        "seed": args.seed,
        "problems": problems,
        **settings.fingerprint(),
    }
    check_run_settings(out, fingerprint)
    if args.report_only:
        return _report_from_trials(args, out, specs, fingerprint, notes)
    stream = None if args.json else sys.stderr
    previous_handler = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        progress = run_trials(
            specs,
            out,
            settings,
            workers=args.workers,
            threads=_threads(args),
            stream=stream,
            ray=args.ray,
        )
    finally:
        signal.signal(signal.SIGTERM, previous_handler)
    failed = [r for r in progress.records if r.status == EXCEPTION]
    if progress.records and len(failed) == len(progress.records):
        # The same error in every trial is the run's input (a missing domain, a bad catalogue),
        # not a result: nothing is reported, and --resume runs them again.
        error = re.sub(r"^[\w.]+: ", "", failed[0].error)  # without the exception's type
        raise ValueError(f"every one of the {len(failed)} trials failed: {error}")
    results = build_results(
        args.suite,
        progress.records,
        settings={**fingerprint, "trials_per_cell": args.trials},
        run={
            "command": _command(args),
            "created": _now(),
            "machine": machine,
            "elapsed_seconds": round(time.perf_counter() - start, 1),
            "reused": progress.reused,
            "ran": progress.ran,
            "planned": len(specs),
            "scenes_generated": progress.scenes_made,
            "workers": args.workers,
            "threads": _threads(args),
            **({"ray": args.ray, "nodes": _nodes(progress.records)} if args.ray else {}),
            "plan_cache": settings.plan_cache is not None,
        },
        scenes=scenes_used(specs),
        notes=notes,
    )
    path = write_results(results, out)
    report, plots = write_report(results, out)
    lines = [
        f"{c['key']}: {c['successes']}/{c['trials']} "
        f"({100 * (c['success_rate'] or 0):.0f} %, 95 % {100 * c['wilson95'][0]:.0f}–"
        f"{100 * c['wilson95'][1]:.0f} %)"
        for c in results["cells"]
    ]
    lines += notes
    lines.append(
        f"ran {progress.ran} trials, reused {progress.reused}; wrote {path}, {report}"
        + "".join(f", {p}" for p in plots)
    )
    payload = {
        "status": "ok",
        "suite": args.suite,
        "results": str(path),
        "report": str(report),
        "plots": [str(p) for p in plots],
        "ran": progress.ran,
        "reused": progress.reused,
        "cells": [
            {k: c[k] for k in ("key", "trials", "successes", "success_rate", "wilson95")}
            for c in results["cells"]
        ],
    }
    if progress.stopped:
        lines.append(
            f"stopped after {len(progress.records)} of {len(specs)} trials: the results and "
            "report are partial; the same command continues the run"
        )
        payload["status"] = "stopped"
    emit(args, payload, "\n".join(lines))
    return EXIT_INTERRUPTED if progress.interrupted else EXIT_OK


def _report_from_trials(
    args: argparse.Namespace,
    out: Path,
    specs: Sequence[TrialSpec],
    fingerprint: dict[str, Any],
    notes: list[str],
) -> int:
    """--report-only for a run folder with trials.jsonl: results, report and plots from the
    finished trials this command asks for (a run that was killed: a partial report). When
    results.json already holds exactly those trials, it is only redrawn (with the scene table
    of the current code)."""
    from p2p_tamp.evaluation.report import (
        RESULTS_FILE,
        build_results,
        read_results,
        write_report,
        write_results,
    )
    from p2p_tamp.evaluation.runner import TRIALS_FILE, read_trials
    from p2p_tamp.evaluation.suites import scenes_used

    found = read_trials(out / TRIALS_FILE)
    records = sorted((found[s.key] for s in specs if s.key in found), key=lambda r: r.key)
    keys = [r.key for r in records]
    previous = out / RESULTS_FILE
    if previous.exists() and [t["key"] for t in read_results(previous)["trials"]] == keys:
        results = {**read_results(previous), "scenes": scenes_used(specs)}
    else:
        results = build_results(
            args.suite,
            records,
            settings={**fingerprint, "trials_per_cell": args.trials},
            run={
                "command": _command(args).replace(" --report-only", ""),
                "created": _now(),
                "machine": _machine(),
                "planned": len(specs),
                "workers": args.workers,
                "threads": _threads(args),
                "from_trials_file": True,
            },
            scenes=scenes_used(specs),
            notes=notes,
        )
    path = write_results(results, out)
    report, plots = write_report(results, out)
    emit(
        args,
        {
            "status": "ok",
            "results": str(path),
            "report": str(report),
            "plots": [str(p) for p in plots],
            "finished": len(records),
            "planned": len(specs),
        },
        f"{len(records)} of {len(specs)} trials finished; wrote {path}, {report}"
        + "".join(f", {p}" for p in plots),
    )
    return EXIT_OK


def _run_horizon(args: argparse.Namespace, out: Path) -> int:
    """Panels c–d: generate `--trials` 8-step trajectories (test-side seed, cached in `out`),
    evaluate each rollout variant on them with the existing model evaluation, and put the
    shipped checkpoints' own eval.json figures (300 trajectories) beside them."""

    import torch

    from p2p_tamp.data.generate import GenerateConfig, generate
    from p2p_tamp.data.shards import read_dataset
    from p2p_tamp.evaluation.horizon_plot import plot_horizons, read_report
    from p2p_tamp.evaluation.model_eval import evaluate_horizons
    from p2p_tamp.evaluation.report import write_report, write_results
    from p2p_tamp.model.checkpoint import load_checkpoint
    from p2p_tamp.planner.methods import get_method

    start = time.perf_counter()
    methods = args.limit_methods or [m for m in method_names() if get_method(m).optimiser == "cem"]
    checkpoints = list(dict.fromkeys(get_method(m).checkpoint for m in methods))
    if not checkpoints:
        raise ValueError("horizon: no method with a learned rollout among --limit-methods")
    seed = HORIZON_DATA_SEED + 1000 * args.seed
    data = out / "horizon-data" / f"traj{HORIZON_STEPS}-n{args.trials}-seed{seed}"
    config = GenerateConfig(
        task="mixed",
        transitions=args.trials,
        workers=max(1, args.workers),
        seed=seed,
        horizon=HORIZON_STEPS,
    )
    stream = None if args.json else sys.stderr
    generate(config, data, resume=(data / "manifest.json").exists(), stream=stream)
    _, arrays = read_dataset(data)
    torch.set_num_threads(_threads(args))
    reports: dict[str, Any] = {}
    shipped: dict[str, Any] = {}
    for name in checkpoints:
        directory = Path(args.model_dir) / name
        loaded = load_checkpoint(directory)
        horizons = evaluate_horizons(loaded.model, arrays)
        reports[name] = {**horizons, "source": str(data)}
        try:
            _, theirs = read_report(directory)
            shipped[name] = {
                **theirs,
                "source": f"{models_name(args.model_dir)}/{name}/eval.json",
            }
        except (ValueError, OSError):
            pass
    plots = [plot_horizons(reports, out / "horizons.png").name]
    if shipped:
        plots.append(plot_horizons(shipped, out / "horizons-shipped.png").name)
    command = (
        f"p2p generate --task mixed --transitions {args.trials} --horizon {HORIZON_STEPS} "
        f"--seed {seed} --out {data}; then per checkpoint: p2p eval-model --model "
        f"{models_name(args.model_dir)}/NAME --data {data}"
    )
    results = {
        "schema": 1,
        "suite": "horizon",
        "run": {
            "command": _command(args),
            "created": _now(),
            "machine": _machine(),
            "elapsed_seconds": round(time.perf_counter() - start, 1),
        },
        "settings": {
            "trajectories": args.trials,
            "seed": seed,
            "model_dir": models_name(args.model_dir),
        },
        "notes": [
            f"equivalent commands: {command}",
            "rollouts: hybrid (solid) and latent (dashed) for every checkpoint; the methods use "
            "points2plans = delta hybrid, points2plans-geo = delta latent, points2plans-delta = "
            "absolute hybrid, erdtransformer = erd latent, pairwise-rd = pairwise latent",
        ],
        "reports": reports,
        "shipped": shipped,
        "plots": plots,
    }
    path = write_results(results, out)
    report, pictures = write_report(results, out)
    lines = [
        f"{name}: h={rows[-1]['h']} hybrid error {rows[-1]['position_error_cm_median']:.2f} cm, "
        f"F1 {rows[-1]['f1_spatial_feasibility']:.3f}"
        for name, rep in reports.items()
        for rows in [rep["hybrid"]]
    ]
    lines.append(f"wrote {path}, {report}" + "".join(f", {p}" for p in pictures))
    emit(
        args,
        {
            "status": "ok",
            "suite": "horizon",
            "results": str(path),
            "report": str(report),
            "plots": [str(p) for p in pictures],
            "summary": {n: r["hybrid"][-1] for n, r in reports.items()},
        },
        "\n".join(lines),
    )
    return EXIT_OK
