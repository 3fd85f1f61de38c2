"""`p2p bench`: the speed targets, measured on this machine, with the figure printed.

Speed is checked here, not in unit tests, because timings on a shared machine flake.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from p2p_tamp.shipped import test_problems


@dataclass(frozen=True)
class BenchFigure:
    """One benchmark's headline figure, its unit, the target, and details."""

    name: str
    value: float
    unit: str
    target: str
    details: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def describe(self) -> str:
        extra = ", ".join(f"{k} {v}" for k, v in self.details.items())
        return f"{self.name}: {self.value:.1f} {self.unit} (target {self.target}; {extra})"


def _check_count(value: int, flag: str) -> None:
    """ValueError naming the command-line flag unless ``value`` is a whole number ≥ 1."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{flag}: must be a whole number of at least 1, got {value!r}")


def bench_datagen(workers: int = 2, transitions: int = 400) -> BenchFigure:
    """Transitions per second of `p2p generate` (mixed tasks, 256×256 renders), wall clock
    including worker start-up, scene creation and shard writing."""
    _check_count(workers, "--workers")
    _check_count(transitions, "--transitions")
    from p2p_tamp.data.generate import GenerateConfig, generate
    from p2p_tamp.sim.scene import CameraSpec

    config = GenerateConfig(
        task="mixed",
        transitions=transitions,
        workers=workers,
        seed=12345,
        shard_size=max(1, transitions // (2 * workers)),
    )
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        manifest = generate(config, out, stream=None)
        seconds = time.perf_counter() - start
    camera = CameraSpec()  # the generators keep the default resolution
    resolution = f"{camera.width}x{camera.height}"
    return BenchFigure(
        "datagen",
        manifest.written / seconds,
        "transitions/s",
        "≥ 40 transitions/s with 2 workers",
        {
            "workers": workers,
            "transitions": manifest.written,
            "seconds": round(seconds, 1),
            "resolution": resolution,
        },
    )


def bench_encoder(batch: int = 512, repeats: int = 10) -> BenchFigure:
    """PointConv encoder forward, µs per object cloud (median over `repeats`)."""
    _check_count(batch, "--batch")
    _check_count(repeats, "--repeats")
    from p2p_tamp.model.bench import bench_encoder as run

    result = run(batch=batch, repeats=repeats)
    details = {k: v for k, v in result.items() if k != "us_per_cloud_median"}
    return BenchFigure(
        "encoder", float(result["us_per_cloud_median"]), "µs/cloud", "≤ 450 µs/cloud", details
    )


def bench_plan(problems: int = 5, samples: int = 256) -> BenchFigure:
    """Median seconds from observation to plan on 4-object packing (`problems` shipped test
    problems, `samples` = CEM K), and the batched population rollout against Algorithm 1's
    per-candidate loop on packing-4-0, same model and K."""
    _check_count(problems, "--problems")
    _check_count(samples, "--samples")

    from p2p_tamp.evaluation.plan_bench import bench_plan as plan
    from p2p_tamp.evaluation.plan_bench import bench_rollout
    from p2p_tamp.optimise.cem import CemConfig
    from p2p_tamp.planner.plan import PlannerConfig

    folder = test_problems() / "packing"
    paths = [folder / f"packing-4-{i}.pddl" for i in range(problems)]
    missing = [str(p) for p in paths if not p.exists()]
    if missing:
        raise ValueError(f"no {missing[0]} in the test catalogue")
    config = PlannerConfig(cem=CemConfig(samples=samples, elites=min(16, samples)))
    timing = plan(paths, config)
    rollout = bench_rollout(paths[0], samples)
    return BenchFigure(
        "plan",
        float(timing["median_seconds"]),  # type: ignore[arg-type]
        "s observation to plan",
        "≤ 5 s (stretch 2 s); batched rollout ≥ 10× the per-candidate loop",
        {
            "per_problem_seconds": timing["seconds"],
            "statuses": timing["statuses"],
            "rollout_batched_s": round(float(rollout["batched_seconds"]), 3),  # type: ignore[arg-type]
            "rollout_loop_s": round(float(rollout["loop_seconds"]), 3),  # type: ignore[arg-type]
            "rollout_speedup": round(float(rollout["speedup"]), 1),  # type: ignore[arg-type]
            "samples": samples,
        },
    )


def bench_stopping(problems: int = 3) -> BenchFigure:
    """points2plans planning time on the first `problems` shipped 5- and 6-object packing
    problems, with the CEM stopping candidates that can no longer become elites and with every
    candidate rolled to the end, each problem both ways in turn: the median speed-up, and how
    many plans are the same."""
    _check_count(problems, "--problems")

    from p2p_tamp.evaluation.plan_bench import bench_stopping as run
    from p2p_tamp.planner.plan import PlannerConfig

    folder = test_problems() / "packing"
    paths = [folder / f"packing-{n}-{i}.pddl" for n in (5, 6) for i in range(problems)]
    missing = [str(p) for p in paths if not p.exists()]
    if missing:
        raise ValueError(f"no {missing[0]} in the test catalogue")
    result = run(paths, PlannerConfig())
    return BenchFigure(
        "stopping",
        float(result["median_speedup"]),  # type: ignore[arg-type]
        "× median planning speed-up from stopping candidates",
        f"the same plans ({len(paths)} of {len(paths)})",
        {k: v for k, v in result.items() if k != "median_speedup"},
    )


def bench_cleaning(problems: int = 5) -> BenchFigure:
    """Mask cleaning on the first `problems` shipped 4-object packing and retrieval scenes: the
    movable objects' cloud extent error against exact masks, as given and cleaned, per mask
    kernel (3 noise draws each), and the seconds one view's segmentation takes either way."""
    _check_count(problems, "--problems")

    from p2p_tamp.evaluation.cleaning import extent_errors

    root = test_problems()
    paths = [
        root / f / f"{f}-4-{i}.pddl" for f in ("packing", "retrieval") for i in range(problems)
    ]
    missing = [str(p) for p in paths if not p.exists()]
    if missing:
        raise ValueError(f"no {missing[0]} in the test catalogue")
    figures = extent_errors(paths, (0, 5, 10))
    return BenchFigure(
        "cleaning",
        float(figures["kernels"]["10"]["cleaned"]["median_cm"]),
        "cm median extent error, kernel 10, cleaned",
        "none set (the planner's noise targets are in p2p evaluate --suite noise)",
        figures,
    )


def bench_symbolic(problems: int = 3) -> BenchFigure:
    """Fast Downward on the first `problems` shipped test problems of every family and size, with
    the planner's search configuration (planning.FAST_DOWNWARD_SEARCH) against
    unified-planning's default lama-first alias: median seconds per solve (fork, translate,
    search, validate) at the largest size, per size, and whether the two give the same plans."""
    _check_count(problems, "--problems")
    import re
    import statistics

    from p2p_tamp.symbolic.pddl import load_task
    from p2p_tamp.symbolic.planning import solve

    root = test_problems()
    sizes = {
        p: int(m.group(1))
        for p in sorted(root.glob("*/*.pddl"))
        if (m := re.search(r"-(\d+)-(\d+)\.pddl$", p.name)) and int(m.group(2)) < problems
    }
    if not sizes:
        raise ValueError(f"no {root}/*/*.pddl: the test catalogue is empty")
    seconds: dict[str, dict[int, list[float]]] = {"ours": {}, "lama-first": {}}
    differ: list[str] = []
    for path, size in sizes.items():
        task = load_task("domains/kitchen.pddl", path)
        plans = []
        for name, params in (("ours", None), ("lama-first", {})):
            result = solve(task, params=params)
            seconds[name].setdefault(size, []).append(result.seconds)
            plans.append(result.skeleton)
        if plans[0] != plans[1]:
            differ.append(path.stem)
    largest = max(seconds["ours"])
    medians = {
        name: {n: round(statistics.median(v), 3) for n, v in sorted(per.items())}
        for name, per in seconds.items()
    }
    return BenchFigure(
        "symbolic",
        medians["ours"][largest],
        f"s median Fast Downward solve at {largest} objects",
        "none set (the proposers suite measures planning time against horizon)",
        {
            "problems": len(sizes),
            "median_s_by_objects": medians["ours"],
            "lama_first_median_s_by_objects": medians["lama-first"],
            "plans_differ": differ,
        },
    )


def bench_observations(problems: int = 5) -> BenchFigure:
    """Plans from the simulator's observation saved as files, in both forms, against plans from
    the simulator, on the first `problems` shipped test problems of every family (sorted by
    name): how many are the same (`evaluation.roundtrip.same_plan`)."""
    _check_count(problems, "--problems")
    from p2p_tamp.evaluation.roundtrip import FORMS, round_trip
    from p2p_tamp.planner.plan import Planner, PlannerConfig

    root = test_problems()
    families = sorted(p.name for p in root.iterdir() if p.is_dir())
    paths = [path for f in families for path in sorted((root / f).glob("*.pddl"))[:problems]]
    if not paths:
        raise ValueError(f"no {root}/*/*.pddl: the test catalogue is empty")
    result = round_trip(Planner(PlannerConfig()), paths)
    same = min(result["identical"][form] for form in FORMS)
    return BenchFigure(
        "observations",
        float(same),
        f"of {len(paths)} plans the same from files (each form)",
        f"all {len(paths)}",
        result,
    )


def bench_engine(problems: int = 5, samples: int = 256) -> BenchFigure:
    """The unified-planning engine's overhead over `Planner.plan` on the same observation:
    per 4-object packing problem, `OneshotPlanner(name="points2plans")` and its `solve` (the
    problem read by PDDLReader) against `Planner.plan`, one after the other, each first in turn,
    after a warm-up of both; median of the differences."""
    _check_count(problems, "--problems")
    _check_count(samples, "--samples")
    import statistics

    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import OneshotPlanner

    import p2p_tamp.up
    from p2p_tamp.data.problems import KITCHEN_DOMAIN, load_problem_scene
    from p2p_tamp.planner.plan import Planner
    from p2p_tamp.planner.problem import load_planning_problem
    from p2p_tamp.sim.robot import SimRobot

    folder = test_problems() / "packing"
    paths = [folder / f"packing-4-{i}.pddl" for i in range(problems)]
    direct = Planner(p2p_tamp.up.EngineSettings(samples=samples).config(None))
    rows: list[dict[str, Any]] = []
    for index, path in enumerate([paths[0], *paths]):  # the first twice: a warm-up
        with SimRobot(load_problem_scene(path)) as robot:
            observation = robot.observe()
        problem = PDDLReader().parse_problem(str(KITCHEN_DOMAIN), str(path))
        params = {"observation": observation, "domain": KITCHEN_DOMAIN, "samples": samples}
        planning = load_planning_problem(path)
        # In turn first and second: the second of two runs is often the faster.
        for first in ("engine", "planner") if index % 2 else ("planner", "engine"):
            start = time.perf_counter()
            if first == "engine":
                with OneshotPlanner(name="points2plans", params=params) as engine:
                    result = engine.solve(problem)
                through_engine = time.perf_counter() - start
            else:
                planned = direct.plan(planning, observation)
                plain = time.perf_counter() - start
        if index:
            rows.append(
                {
                    "problem": path.stem,
                    "engine_s": round(through_engine, 3),
                    "planner_s": round(plain, 3),
                    "status": result.status.name,
                    "planner_status": planned.status.value,
                }
            )
    overhead = statistics.median(r["engine_s"] - r["planner_s"] for r in rows)
    return BenchFigure(
        "engine", overhead, "s median overhead of the engine", "< 0.3 s", {"problems": rows}
    )


def bench_view(problems: int = 5, samples: int = 256) -> BenchFigure:
    """The plan page (`evaluation.view`) of 4-object packing problems, planned and executed:
    its size and the seconds to build and write it from the plan (median over the problems;
    planning and execution not counted)."""
    _check_count(problems, "--problems")
    _check_count(samples, "--samples")
    import statistics
    from pathlib import Path

    from p2p_tamp.data.problems import load_problem_scene
    from p2p_tamp.evaluation.view import view_data, write_page
    from p2p_tamp.optimise.cem import CemConfig
    from p2p_tamp.planner.episode import run_episode
    from p2p_tamp.planner.plan import Planner, PlannerConfig
    from p2p_tamp.planner.problem import load_planning_problem
    from p2p_tamp.sim.robot import SimRobot

    planner = Planner(PlannerConfig(cem=CemConfig(samples=samples)))
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as out:
        for i in range(problems):
            path = test_problems() / "packing" / f"packing-4-{i}.pddl"
            with SimRobot(load_problem_scene(path)) as robot:
                episode = run_episode(
                    planner, load_planning_problem(path), robot, execute_plan=True
                )
                scene_map = robot.scene_map()
            start = time.perf_counter()
            page = write_page(
                view_data(episode.plan, episode.execution, scene_map), Path(out, f"{i}.html")
            )
            seconds = time.perf_counter() - start
            rows.append(
                {
                    "problem": path.stem,
                    "steps": len(episode.plan.plan),
                    "bytes": page.stat().st_size,
                    "write_s": round(seconds, 3),
                }
            )
    return BenchFigure(
        "view",
        statistics.median(r["write_s"] for r in rows),
        "s median to write a 4-object packing page",
        "< 1 s, < 5 MB",
        {"largest_bytes": max(r["bytes"] for r in rows), "problems": rows},
    )


BENCHMARKS: dict[str, Callable[[argparse.Namespace], BenchFigure]] = {
    "datagen": lambda a: bench_datagen(a.workers, a.transitions),
    "encoder": lambda a: bench_encoder(a.batch, a.repeats),
    "plan": lambda a: bench_plan(a.problems, a.samples),
    "cleaning": lambda a: bench_cleaning(a.problems),
    "symbolic": lambda a: bench_symbolic(a.problems),
    "stopping": lambda a: bench_stopping(a.problems),
    "observations": lambda a: bench_observations(a.problems),
    "engine": lambda a: bench_engine(a.problems, a.samples),
    "view": lambda a: bench_view(a.problems, a.samples),
}
