"""Symbolic planning with unified-planning engines, in a killable worker process.

Why a worker process: unified-planning's Fast Downward engine runs the planner as a subprocess and
does not reliably stop it when a timeout fires, and pyperplan runs in-process with no timeout at all.
Each solve therefore runs in a forked child that leads its own process group; on timeout we kill the
whole group, so no planner process outlives the call.

A `PlanCache` keeps solved and unsolvable outcomes on disk: the methods of an evaluation plan
the same scene from the same detected state, and a planner is deterministic, so the second call
reads the first's plan (≈ 0.5 s of Fast Downward and validation saved).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import multiprocessing
import multiprocessing.connection
import os
import shutil
import signal
import tempfile
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Final

import unified_planning.model as up_model
from unified_planning.engines import CompilationKind, PlanGenerationResultStatus
from unified_planning.plans import ActionInstance, SequentialPlan
from unified_planning.shortcuts import Compiler, OneshotPlanner, PlanValidator

from p2p_tamp.symbolic.pddl import PddlTask
from p2p_tamp.symbolic.records import GroundAction, PlanStatus, Skeleton, SymbolicPlanResult

PLANNERS = ("fast-downward", "pyperplan")

# pyperplan handles typed STRIPS only; these compilations (in order) bring richer PDDL down to that.
_STRIPS_COMPILATIONS = (
    CompilationKind.QUANTIFIERS_REMOVING,
    CompilationKind.GROUNDING,
    CompilationKind.CONDITIONAL_EFFECTS_REMOVING,
    CompilationKind.DISJUNCTIVE_CONDITIONS_REMOVING,
    CompilationKind.NEGATIVE_CONDITIONS_REMOVING,
)
_COMPILATIONS = {"fast-downward": (), "pyperplan": _STRIPS_COMPILATIONS}

#: Fast Downward's lama-first search (unified-planning's default alias), with the heuristics'
#: negated axioms over-approximated (``axioms=approximate_negative``). By default FD writes the
#: negation of a derived predicate as a DNF of its rules' negations: `pick`'s "nothing is on ?a"
#: over n movables, whose `on` values share one (n + 4)-valued variable, becomes (n + 3)^(n - 1)
#: rules per object: 354,571 unary operators and 3.6 s of heuristic set-up on 6-object packing,
#: against 290 and 0.01 s. The search still evaluates axioms exactly: plans stay valid.
FAST_DOWNWARD_SEARCH = (
    "let(hlm,eval_modify_costs(landmark_sum(lm_factory=lm_reasonable_orders_hps(lm_rhw()),"
    "pref=false,axioms=approximate_negative),cost_type=one),"
    "let(hff,eval_modify_costs(ff(axioms=approximate_negative),cost_type=one),"
    "lazy_greedy([hff,hlm],preferred=[hff,hlm],cost_type=one,reopen_closed=false)))"
)
ENGINE_PARAMS: dict[str, dict[str, str]] = {
    "fast-downward": {"fast_downward_search_config": FAST_DOWNWARD_SEARCH},
    "pyperplan": {},
}

_SOLVED = {
    PlanGenerationResultStatus.SOLVED_SATISFICING,
    PlanGenerationResultStatus.SOLVED_OPTIMALLY,
}
_INFEASIBLE = {
    PlanGenerationResultStatus.UNSOLVABLE_PROVEN,
    PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY,
}


def compile_problem(
    problem: up_model.Problem, kinds: tuple[CompilationKind, ...]
) -> tuple[up_model.Problem, Callable[[ActionInstance], ActionInstance | None]]:
    """Apply compilations that the problem needs; return it and a map back to original actions."""
    maps: list[Callable[[ActionInstance], ActionInstance | None]] = []
    for kind in kinds:
        # unified-planning's own grounder: the Fast Downward one emits clashing action names
        # for actions whose grounding splits (seen with imply/forall preconditions).
        name = "up_grounder" if kind == CompilationKind.GROUNDING else None
        with Compiler(name=name, problem_kind=problem.kind, compilation_kind=kind) as compiler:
            result = compiler.compile(problem, kind)
        assert result.problem is not None and result.map_back_action_instance is not None
        problem = result.problem
        maps.append(result.map_back_action_instance)

    def map_back(action: ActionInstance) -> ActionInstance | None:
        current: ActionInstance | None = action
        for step in reversed(maps):
            if current is None:
                return None
            current = step(current)
        return current

    return problem, map_back


def _to_ground(action: ActionInstance) -> GroundAction:
    return GroundAction(action.action.name, tuple(str(p) for p in action.actual_parameters))


def _solve_in_child(
    task: PddlTask,
    planner: str,
    params: Mapping[str, str],
    send: multiprocessing.connection.Connection,
    workdir: str,
) -> None:
    os.setsid()  # lead a new process group so the parent can kill the planner's children too
    # Fast Downward writes its translation and plan files into the working directory: two
    # planners started from one directory (sweep workers, catalogue jobs) read each other's.
    os.chdir(workdir)
    try:
        problem = task.problem
        map_back: Callable[[ActionInstance], ActionInstance | None] = lambda a: a  # noqa: E731
        with OneshotPlanner(name=planner, params=dict(params)) as engine:
            if not engine.supports(problem.kind):
                problem, map_back = compile_problem(problem, _COMPILATIONS[planner])
            result = engine.solve(problem)
        if result.status in _SOLVED:
            assert isinstance(result.plan, SequentialPlan)
            actions = []
            for instance in result.plan.actions:
                original = map_back(instance)
                if original is not None:
                    actions.append(_to_ground(original))
            send.send(("solved", actions, ""))
        elif result.status in _INFEASIBLE:
            send.send(("infeasible", [], str(result.status.name)))
        else:
            send.send(("error", [], f"planner returned {result.status.name}"))
    except Exception as error:  # report, never hang the parent
        send.send(("error", [], f"{type(error).__name__}: {error}"))
    finally:
        send.close()


def _kill_group(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(pid, signal.SIGKILL)


def validate(task: PddlTask, skeleton: Skeleton) -> tuple[bool, str]:
    """Check a plan with unified-planning's sequential plan validator: (valid, reason)."""
    try:
        plan = SequentialPlan([task.action_instance(a) for a in skeleton.actions])
    except ValueError as error:
        return False, str(error)
    with PlanValidator(problem_kind=task.problem.kind, plan_kind=plan.kind) as validator:
        result = validator.validate(task.problem, plan)
    return result.status.name == "VALID", str(result.reason or "")


#: Bump when what a cache entry holds changes: older entries are then never read.
_CACHE_FORMAT: Final = 1
#: The packages whose versions can change a plan (their releases are part of the key).
_PLANNER_PACKAGES: Final = ("unified-planning", "up-fast-downward", "up-pyperplan")
_CACHED: Final = (PlanStatus.SOLVED, PlanStatus.INFEASIBLE)


@functools.cache
def _versions() -> dict[str, str]:
    found = {}
    for package in _PLANNER_PACKAGES:
        try:
            found[package] = version(package)
        except PackageNotFoundError:
            found[package] = ""
    return found


_INIT: Final = "initial values = [\n"


def _printed(problem: up_model.Problem) -> str:
    """The problem as unified-planning prints it, its initial values sorted and without those
    equal to their fluent's default: unified-planning 1.3 writes every default into the
    explicit values once `initial_values` is read (`TransitionModel` reads it), so the plain print
    of one problem changes with what was done with it."""
    text = str(problem)
    head, rest = text.split(_INIT, 1)
    tail = rest[rest.index("]\n\n") :]
    defaults = problem.fluents_defaults
    init = sorted(
        f"  {k} := {v}\n"
        for k, v in problem.explicit_initial_values.items()
        if v is not defaults.get(k.fluent())
    )
    return head + _INIT + "".join(init) + tail


@dataclass(frozen=True)
class PlanCache:
    """Planner outcomes in `folder`, one JSON file per call, keyed by a hash of everything the
    planner reads: the whole task as unified-planning prints it (domain, objects, :init, goal,
    forbidden actions), the planner, its parameters and the planner packages' versions. Only
    solved and unsolvable outcomes are kept (a timeout or an error may not recur). Processes
    may share a folder: an entry is written to a temporary file and renamed into place."""

    folder: Path

    def key(self, task: PddlTask, planner: str, params: Mapping[str, str]) -> str:
        text = json.dumps(
            [_CACHE_FORMAT, planner, sorted(params.items()), _versions(), _printed(task.problem)]
        )
        return hashlib.sha256(text.encode()).hexdigest()

    def load(self, key: str) -> SymbolicPlanResult | None:
        """The stored outcome (its `seconds`: the original call's), or None."""
        try:
            data = json.loads((self.folder / f"{key}.json").read_text())
        except (OSError, ValueError):
            return None  # absent, or unreadable: plan again
        skeleton = data["skeleton"]
        return SymbolicPlanResult(
            PlanStatus(data["status"]),
            data["planner"],
            None
            if skeleton is None
            else Skeleton(tuple(GroundAction(n, tuple(a)) for n, a in skeleton)),
            data["valid"],
            data["seconds"],
            data["message"],
        )

    def store(self, key: str, result: SymbolicPlanResult) -> None:
        if result.status not in _CACHED:
            return
        skeleton = result.skeleton
        data = {
            "status": result.status.value,
            "planner": result.planner,
            "skeleton": None if skeleton is None else [[a.name, a.args] for a in skeleton.actions],
            "valid": result.valid,
            "seconds": result.seconds,
            "message": result.message,
        }
        self.folder.mkdir(parents=True, exist_ok=True)
        partial = self.folder / f"{key}.{os.getpid()}.tmp"
        partial.write_text(json.dumps(data))
        partial.replace(self.folder / f"{key}.json")


def solve(
    task: PddlTask,
    planner: str = "fast-downward",
    timeout: float = 60.0,
    params: Mapping[str, str] | None = None,
    cache: PlanCache | None = None,
) -> SymbolicPlanResult:
    """Plan for `task` with `planner` (one of PLANNERS) within `timeout` seconds, then validate.
    params: the unified-planning engine's parameters (default: ENGINE_PARAMS[planner]; {} is
    unified-planning's own default, for Fast Downward its lama-first alias). cache: an outcome
    stored there for the same call is returned instead of planning (its `seconds` then the
    lookup's), and a new one is stored."""
    if planner not in PLANNERS:
        raise ValueError(f"unknown planner {planner!r}; known: {', '.join(PLANNERS)}")
    if timeout <= 0:
        raise ValueError(f"timeout must be positive, got {timeout}")
    params = ENGINE_PARAMS[planner] if params is None else params
    if cache is None:
        return _solve(task, planner, timeout, params)
    start = time.perf_counter()
    key = cache.key(task, planner, params)
    stored = cache.load(key)
    if stored is not None:
        return replace(stored, seconds=time.perf_counter() - start)
    result = _solve(task, planner, timeout, params)
    cache.store(key, result)
    return result


def _solve(
    task: PddlTask, planner: str, timeout: float, params: Mapping[str, str]
) -> SymbolicPlanResult:
    start = time.perf_counter()
    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)
    workdir = tempfile.mkdtemp(prefix="p2p_planner_")
    child = context.Process(
        target=_solve_in_child,
        args=(task, planner, params, send, workdir),
        daemon=True,
    )
    child.start()
    send.close()
    try:
        ready = receive.poll(timeout)
        outcome = receive.recv() if ready else None
    except EOFError:  # the child died without reporting
        outcome = ("error", [], f"planner process exited with code {child.exitcode}")
    finally:
        assert child.pid is not None
        _kill_group(child.pid)
        child.kill()  # in case the timeout fired before the child became a group leader
        child.join()
        receive.close()
        shutil.rmtree(workdir, ignore_errors=True)
    seconds = time.perf_counter() - start
    if outcome is None:
        return SymbolicPlanResult(PlanStatus.TIMEOUT, planner, None, None, seconds, "timed out")
    kind, actions, message = outcome
    if kind != "solved":
        status = PlanStatus.INFEASIBLE if kind == "infeasible" else PlanStatus.ERROR
        return SymbolicPlanResult(status, planner, None, None, seconds, message)
    skeleton = Skeleton(tuple(actions))
    valid, reason = validate(task, skeleton)
    return SymbolicPlanResult(PlanStatus.SOLVED, planner, skeleton, valid, seconds, reason)
