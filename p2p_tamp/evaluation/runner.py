"""The trial runner of `p2p evaluate`: trials in worker processes, one JSON line per finished
trial, resumable.

* Workers: a `ProcessPoolExecutor` with the spawn context (each worker its own PyBullet clients
  and torch threads; not a `multiprocessing.Pool`, whose daemonic workers may not start the
  symbolic planner's killable child process, see `evaluation/sweep.py`). A worker holds one
  `Planner` per method, made on its first trial of that method (the checkpoint is what costs);
  each trial sets the planner's config to its cell's, with the trial's seed. `workers=0` runs the
  trials in this process (debugging, tests).
* One trial is `evaluation.sweep.run_trial` (plan with `Planner`, execute with
  `planner.episode.run_episode`, classify): the one planner and the one success check.
* Resume: every finished trial is appended to `<out>/trials.jsonl` as one line and flushed. On
  start the lines are read back (a line cut short by a kill is ignored) and their trials are not
  run again, except trials that ended in an exception (`status == "exception"`), which are
  retried; when a key appears twice the later line wins.
* What a resumed run must share with the run it continues (`<out>/run.json`): the suite, the
  seed and everything that changes how a trial is computed (planner budgets, checkpoints).
  Trials per cell, workers and restrictions of methods / sizes may change between runs; the
  results hold the trials this run asked for.
* Determinism: a trial depends only on its scene, seed and settings, so a resumed run ends with
  the same results as an uninterrupted one, except the wall-clock fields (`seconds`,
  `wall_seconds`, the medians of them, `created`, `elapsed_seconds`; see `report.comparable`) and,
  for a trial that ran close to the planner's wall-clock timeout, its outcome (a slower or
  faster machine may time out one trial and not another). Torch results can change in the last
  bits with the number of threads, so compare runs with the same `--threads`.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import re
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, as_completed, wait
from dataclasses import asdict, dataclass, field
from multiprocessing.connection import wait as wait_ready
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final, TextIO

from p2p_tamp.evaluation.suites import PLANNER_SKELETONS, SEARCH_SKELETONS, Cell, TrialSpec
from p2p_tamp.files import atomic_write_bytes
from p2p_tamp.processes import die_with_parent
from p2p_tamp.progress import ProgressBar
from p2p_tamp.shipped import MODELS, models_name

if TYPE_CHECKING:
    from p2p_tamp.cluster import Bundle
    from p2p_tamp.evaluation.sweep import Outcome
    from p2p_tamp.language.endpoint import LlmSettings
    from p2p_tamp.planner.plan import Planner, PlannerConfig

TRIALS_FILE: Final = "trials.jsonl"
RUN_FILE: Final = "run.json"
SCENES_DIR: Final = "scenes"
#: Status of a trial that raised (retried on resume).
EXCEPTION: Final = "exception"


@dataclass(frozen=True)
class PlannerSettings:
    """What every trial's planner shares (the suite seed and cell add the rest)."""

    model_dir: str = str(MODELS)
    samples: int = 256
    iterations: int = 4
    timeout: float = 120.0
    llm: LlmSettings | None = None
    skeletons: int = PLANNER_SKELETONS  # per proposer (PlannerConfig.skeletons)
    clearance: float | None = None  # PlannerConfig.clearance (m); None: the planner's
    constraints: str = "geometric"  # PlannerConfig.constraints
    prefer: str = "first"  # PlannerConfig.prefer
    extents: str = "crop"  # PlannerConfig.extents
    #: ProposerConfig.plan_cache: the workers share the planner's outcomes through it (the
    #: methods of a scene mostly detect the same state); not part of the fingerprint, since
    #: it changes timings only.
    plan_cache: str | None = None
    #: the domain of the catalogue's problems (None: found beside or above each, else shipped)
    domain: str | None = None
    #: a folder where each failed trial's plan page (`evaluation.view`) is written; None: none.
    #: Not part of the fingerprint: it adds files, it changes no outcome.
    views: str | None = None

    def fingerprint(self) -> dict[str, Any]:
        """The settings a resumed run must share (the llm endpoint by URL and model only)."""
        llm = None if self.llm is None else {"base_url": self.llm.base_url, "model": self.llm.model}
        # the shipped checkpoints by the name the repository gives them: reports and run.json
        # name no machine's paths, and an installed package's run resumes from a checkout
        return {
            "model_dir": models_name(self.model_dir),
            "samples": self.samples,
            "iterations": self.iterations,
            "timeout": self.timeout,
            "skeletons": self.skeletons,
            "llm": llm,
            # only when set, so that runs made before it existed still resume
            **({"clearance": self.clearance} if self.clearance is not None else {}),
            **({"constraints": self.constraints} if self.constraints != "geometric" else {}),
            **({"prefer": self.prefer} if self.prefer != "first" else {}),
            # "cloud", the default before 2026-12-24, only when set: older runs still resume
            **({"extents": self.extents} if self.extents != "cloud" else {}),
            **({"domain": self.domain} if self.domain is not None else {}),
        }


@dataclass(frozen=True)
class TrialRecord:
    """One finished trial. failure: "" on success, else a category of `sweep.FAILURES` (or
    "exception"); reason: the detailed outcome; seconds: `PlanResult.seconds` per stage of the
    first plan, and "replanning": the total of every replan after it (after an `open` that
    looked inside, closed-loop replans); wall_seconds: the whole trial (load, plan, execute,
    replans); skeleton: the task plan judged by `skeleton_correct` (the accepted one, else the
    first tried; only where the suite checks it: None otherwise, or when no skeleton was
    proposed)."""

    suite: str
    cell: Cell
    scene: str
    index: int
    seed: int
    status: str
    success: bool
    failure: str
    reason: str
    score: float
    steps: int
    replans: int
    proposer_used: str
    seconds: dict[str, float]
    wall_seconds: float
    skeleton: str | None = None
    skeleton_correct: bool | None = None
    error: str = ""
    attempts: int = 0
    #: Every move of the first plan's proposer chain to the next proposer, one line each
    #: (`planner.records.Fallback`): a plan from a proposer other than the cell's first says why.
    fallbacks: tuple[str, ...] = ()
    #: the failed trial's plan page, relative to the run folder ("" when none was written)
    view: str = ""
    #: the Ray node that ran it (`--ray`; "" for this machine's workers)
    node: str = ""
    #: The commit of the code that ran the trial (`source_commit`; "" where not known): a run
    #: resumed after the code changed holds trials of more than one.
    commit: str = ""

    @property
    def key(self) -> str:
        return f"{self.suite}|{self.cell.key}|{self.index}"

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["cell"] = self.cell.to_dict()
        data["fallbacks"] = list(self.fallbacks)
        data["key"] = self.key
        return data

    @classmethod
    def failed(cls, spec: TrialSpec, commit: str, error: str, wall_seconds: float) -> TrialRecord:
        """The record of a trial that raised (or whose worker died): status "exception"."""
        return cls(
            suite=spec.suite,
            cell=spec.cell,
            scene=spec.scene,
            index=spec.index,
            seed=spec.seed,
            commit=commit,
            status=EXCEPTION,
            success=False,
            failure=EXCEPTION,
            reason=EXCEPTION,
            score=0.0,
            steps=0,
            replans=0,
            proposer_used="",
            seconds={},
            wall_seconds=wall_seconds,
            error=error,
        )

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrialRecord:
        values = {k: v for k, v in data.items() if k != "key"}
        values["cell"] = Cell.from_dict(values["cell"])
        values["fallbacks"] = tuple(values.get("fallbacks", ()))
        return cls(**values)


# --- the trial, in a worker -------------------------------------------------------------------

_STATE: dict[str, Any] = {"planners": {}, "settings": PlannerSettings()}


def _init(settings: PlannerSettings, threads: int) -> None:
    import torch

    die_with_parent()
    # A Ctrl-C at the terminal reaches the whole process group: the parent alone decides what
    # stops (it lets the running trials finish, see `_execute`).
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    torch.set_num_threads(threads)
    _STATE["planners"] = {}
    _STATE["settings"] = settings


def source_commit() -> str:
    """The short git commit this package's code came from ("" outside a git checkout);
    uncommitted changes are not shown."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            cwd=Path(__file__).resolve().parent,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return ""
    return head.stdout.strip() if head.returncode == 0 else ""


def planner_config(spec: TrialSpec, settings: PlannerSettings) -> PlannerConfig:
    """The planner configuration of one trial: the run's settings with its cell's options."""
    from p2p_tamp.optimise.cem import CemConfig
    from p2p_tamp.planner.plan import PlannerConfig
    from p2p_tamp.proposers import ProposerConfig

    cell = spec.cell
    return PlannerConfig(
        method=cell.method,
        proposers=cell.proposers,
        proposer=ProposerConfig(
            timeout=min(30.0, settings.timeout),
            llm=settings.llm if "llm" in cell.proposers else None,
            plan_cache=None if settings.plan_cache is None else Path(settings.plan_cache),
        ),
        cem=CemConfig(
            samples=settings.samples,
            iterations=settings.iterations,
            elites=min(CemConfig().elites, settings.samples),
        ),
        skeletons=SEARCH_SKELETONS if cell.search else settings.skeletons,
        timeout=settings.timeout,
        seed=spec.seed,
        feasibility_facts=cell.feasibility_facts,
        mask_kernel=cell.mask_kernel,
        clean_masks=cell.clean_masks,
        **({} if settings.clearance is None else {"clearance": settings.clearance}),
        constraints=settings.constraints,
        prefer=settings.prefer,
        extents=settings.extents,
    )


def _planner(spec: TrialSpec, settings: PlannerSettings) -> Planner:
    from p2p_tamp.planner.plan import Planner

    cell, config = spec.cell, planner_config(spec, settings)
    planners: dict[tuple[str, str], Planner] = _STATE["planners"]
    key = (settings.model_dir, cell.method)
    planner = planners.get(key)
    if planner is None:
        planner = planners[key] = Planner(config, settings.model_dir)
    planner.config = config  # the checkpoint is the method's; the config is the trial's
    return planner


def run_one(spec: TrialSpec, settings: PlannerSettings | None = None) -> TrialRecord:
    """Run one trial here (in a worker or this process); an exception becomes the record's
    error (status "exception"), never the caller's."""
    from p2p_tamp.evaluation.sweep import run_trial

    settings = settings if settings is not None else _STATE["settings"]
    start = time.perf_counter()
    if "commit" not in _STATE:
        _STATE["commit"] = source_commit()  # once per process: a worker, or this one
    base: dict[str, Any] = {
        "suite": spec.suite,
        "cell": spec.cell,
        "scene": spec.scene,
        "index": spec.index,
        "seed": spec.seed,
        "commit": _STATE["commit"],
    }
    try:
        planner = _planner(spec, settings)
        domain = scene_domain(spec, settings.domain)
        outcome = run_trial(
            planner,
            spec.scene,
            closed_loop=spec.cell.closed_loop,
            domain=domain,
            occlusion=spec.cell.occlusion,
        )
        plan = outcome.plan
        skeleton, correct = None, None
        if spec.check_skeleton:
            skeleton, correct = judge_skeleton(spec.scene, plan, domain)
        view = ""
        if settings.views is not None and not outcome.success:
            view = write_trial_view(spec, outcome, Path(settings.views))
        return TrialRecord(
            **base,
            status=plan.status.value,
            success=outcome.success,
            failure=outcome.failure,
            reason=outcome.reason,
            score=round(float(plan.score), 4),
            steps=len(plan.plan),
            replans=len(outcome.episode.replans),
            proposer_used=plan.proposer,
            seconds={
                **{k: round(float(v), 3) for k, v in asdict(plan.seconds).items()},
                "replanning": round(sum(r.seconds.total for r in outcome.episode.replans), 3),
            },
            wall_seconds=round(time.perf_counter() - start, 3),
            skeleton=skeleton,
            skeleton_correct=correct,
            attempts=len(plan.attempts),
            fallbacks=tuple(str(f) for f in plan.proposer_log.fallbacks),
            view=view,
        )
    except Exception as error:  # one trial's failure must not end the run
        # The exception's first line: some (qhull's) run to dozens of lines.
        last = traceback.format_exception_only(type(error), error)[-1].strip().splitlines()[0]
        return TrialRecord.failed(
            spec, _STATE["commit"], last, round(time.perf_counter() - start, 3)
        )


def write_trial_view(spec: TrialSpec, outcome: Outcome, folder: Path) -> str:
    """The trial's plan page in `folder`, named after the trial; its path relative to the run
    folder (`folder`'s parent)."""
    from p2p_tamp.evaluation.view import view_data, write_page

    folder.mkdir(parents=True, exist_ok=True)
    name = re.sub(r"[^\w.-]+", "_", spec.key) + ".html"
    write_page(view_data(outcome.plan, outcome.episode.execution, outcome.scene_map), folder / name)
    return f"{folder.name}/{name}"


def scene_domain(spec: TrialSpec, domain: str | None = None) -> Path | None:
    """The kitchen domain for a generated scene (written for it, outside the catalogue's
    tree); for one of the catalogue, `domain`, or None: found beside or above it, or shipped,
    as `p2p plan` finds it."""
    from p2p_tamp.data.problems import KITCHEN_DOMAIN

    if not spec.shipped:
        return KITCHEN_DOMAIN
    return None if domain is None else Path(domain)


def judge_skeleton(
    scene: str, plan: Any, domain: Path | None = None
) -> tuple[str | None, bool | None]:
    """(skeleton text, correct): the accepted skeleton (else the first one tried) replayed from
    the problem's TRUE :init with its own task: correct iff every action is applicable in turn
    and the goal holds at the end. (None, False) when no skeleton was proposed."""
    from p2p_tamp.planner.problem import load_planning_problem
    from p2p_tamp.symbolic.records import GroundAction, PlanStatus
    from p2p_tamp.symbolic.successors import TransitionModel

    attempts = plan.attempts
    if not attempts:
        return None, False
    text = attempts[0].skeleton
    if plan.status is PlanStatus.SOLVED and plan.skeleton is not None:
        text = str(plan.skeleton)
    actions = [GroundAction.parse(a.strip()) for a in text.split("→") if a.strip()]
    task = load_planning_problem(scene, domain).task
    with TransitionModel(task) as transitions:
        _, state = transitions.replay(actions)
    return text, state is not None and task.goal().satisfied_by(state)


# --- scenes ----------------------------------------------------------------------------------


SceneJob = tuple[str, int, int, str, str]  # family, objects, index, folder, shift


def missing_scenes(specs: Iterable[TrialSpec]) -> list[SceneJob]:
    """(family, objects, index, folder, shift) of every generated scene the specs need and that
    is not written yet (the .pddl is moved into place last, so its presence means complete)."""
    seen: set[str] = set()
    out = []
    for spec in specs:
        if spec.shipped or spec.scene in seen:
            continue
        seen.add(spec.scene)
        if not Path(spec.scene).exists():
            folder = str(Path(spec.scene).parent)
            out.append((spec.cell.family, spec.cell.objects, spec.index, folder, spec.cell.shift))
    return sorted(out)


def make_scene(job: SceneJob) -> str:
    """Draw held-out scene `<family>-<objects>-<index>` from the test split's seed sequence
    (under the named shift, if any) into `folder` (written in a temporary folder first, then
    moved: scene file, then the .pddl)."""
    import os
    import shutil

    from p2p_tamp.data.problems import SPLIT_SEEDS, generate_problems
    from p2p_tamp.sim.generate import GENERALIZATION_SHIFTS

    family, objects, index, folder, shift = job
    tmp = Path(folder) / f".tmp-{family}-{objects}-{index}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        (written,) = generate_problems(
            family,
            objects,
            SPLIT_SEEDS["test"],
            1,
            tmp,
            start=index,
            shift=GENERALIZATION_SHIFTS[shift] if shift else None,
        )
        os.replace(written.scene_path, Path(folder) / written.scene_path.name)
        os.replace(written.pddl_path, Path(folder) / written.pddl_path.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return written.name


# --- the run ---------------------------------------------------------------------------------


@dataclass
class Progress:
    """What a run did: trials found finished, run now, and the records for the specs."""

    reused: int = 0
    ran: int = 0
    scenes_made: int = 0
    records: list[TrialRecord] = field(default_factory=list)
    stopped: bool = False  # interrupted or stop_after reached: not every spec has a record
    interrupted: bool = False  # KeyboardInterrupt (Ctrl-C, or SIGTERM through the CLI)


def read_trials(path: Path) -> dict[str, TrialRecord]:
    """The finished trials of a trials.jsonl by key (later lines win; a cut line is skipped)."""
    found: dict[str, TrialRecord] = {}
    if not path.exists():
        return found
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        try:
            record = TrialRecord.from_dict(json.loads(line))
        except (json.JSONDecodeError, TypeError, KeyError):
            continue  # the line a killed run was writing
        found[record.key] = record
    return found


def check_run_settings(out: Path, settings: dict[str, Any]) -> None:
    """Write `out/run.json`, or check that a run already there was made with `settings`."""
    path = out / RUN_FILE
    if path.exists():
        previous = json.loads(path.read_text())
        if previous != settings:
            diff = ", ".join(
                f"{k}: {previous.get(k)!r} → {v!r}"
                for k, v in settings.items()
                if previous.get(k) != v
            )
            raise ValueError(f"{out}: holds a run with other settings ({diff}); use another --out")
        return
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(settings, indent=1, sort_keys=True) + "\n")


def run_trials(
    specs: Sequence[TrialSpec],
    out: Path | str,
    settings: PlannerSettings,
    *,
    workers: int = 1,
    threads: int = 1,
    stream: TextIO | None = sys.stderr,
    stop_after: int | None = None,
    ray: str | None = None,
) -> Progress:
    """Run every spec without a finished record in `out/trials.jsonl`, appending each as it
    finishes; return the records of all specs that have one (sorted by key). stop_after: stop
    once that many trials were run now (what an interrupted run leaves; for tests). A
    KeyboardInterrupt stops the run instead of propagating: no new trial starts, the running
    ones finish and are recorded (a second interrupt abandons them; resuming runs them again),
    and the progress says `interrupted`. ray: a cluster's address (`cluster.connect`) to run the
    trials on instead of `workers` local processes (the same records, in the same file)."""
    if workers < 0:
        raise ValueError(f"workers: must be at least 0, got {workers}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    trials_path = out / TRIALS_FILE
    finished = {k: r for k, r in read_trials(trials_path).items() if r.status != EXCEPTION}
    wanted = {s.key: s for s in specs}
    pending = [s for s in specs if s.key not in finished]
    progress = Progress(reused=len(wanted) - len(pending))
    scenes = missing_scenes(pending)
    for _, _, _, folder, _ in scenes:
        Path(folder).mkdir(parents=True, exist_ok=True)
    new: list[TrialRecord] = []
    if trials_path.exists() and trials_path.stat().st_size:
        with trials_path.open("rb+") as raw:
            raw.seek(-1, 2)
            if raw.read(1) != b"\n":
                raw.write(b"\n")  # end the line a killed run was writing: it stays unread
    with trials_path.open("a") as sink:

        def record(trial: TrialRecord) -> None:
            sink.write(json.dumps(trial.to_dict(), sort_keys=True) + "\n")
            sink.flush()
            new.append(trial)

        if pending:
            try:
                if ray is not None:
                    _execute_on_ray(pending, scenes, settings, ray, out, stream, stop_after, record)
                else:
                    _execute(
                        pending, scenes, settings, workers, threads, stream, stop_after, record
                    )
            except KeyboardInterrupt:
                progress.interrupted = True
    progress.ran = len(new)
    progress.scenes_made = len(scenes)
    finished.update({r.key: r for r in new})
    progress.records = sorted((finished[k] for k in wanted if k in finished), key=lambda r: r.key)
    progress.stopped = len(progress.records) < len(wanted)
    return progress


def _describe(trial: TrialRecord) -> str:
    outcome = "success" if trial.success else trial.failure
    return f"{trial.cell.method} {trial.cell.family}-{trial.cell.objects}-{trial.index}: {outcome}"


def _execute(
    pending: list[TrialSpec],
    scenes: list[SceneJob],
    settings: PlannerSettings,
    workers: int,
    threads: int,
    stream: TextIO | None,
    stop_after: int | None,
    record: Any,
) -> None:
    limit = len(pending) if stop_after is None else min(stop_after, len(pending))
    if workers == 0:
        import torch

        before = torch.get_num_threads()
        torch.set_num_threads(threads)
        _STATE["settings"] = settings
        try:
            if scenes:
                bar = ProgressBar(len(scenes), "scenes", stream)
                for i, job in enumerate(scenes):
                    bar.update(i + 1, make_scene(job))
            bar = ProgressBar(limit, "trials", stream)
            for i, spec in enumerate(pending[:limit]):
                trial = run_one(spec, settings)
                record(trial)
                bar.update(i + 1, _describe(trial))
        finally:
            torch.set_num_threads(before)
        return
    context = multiprocessing.get_context("spawn")
    # Not a multiprocessing.Pool: its daemonic workers may not start the symbolic planner's
    # killable child process.
    size = min(workers, max(len(pending), len(scenes)))
    pool = ProcessPoolExecutor(size, context, _init, (settings, threads))
    abandon = False
    try:
        if scenes:
            bar = ProgressBar(len(scenes), "scenes", stream)
            jobs = [pool.submit(make_scene, job) for job in scenes]
            for i, made in enumerate(as_completed(jobs)):
                bar.update(i + 1, made.result())
        bar = ProgressBar(limit, "trials", stream)
        # One trial per worker at a time, the next handed out as one finishes: a stop lets only
        # the trials that have started finish (the executor would have queued more).
        queue = iter(pending[:limit])
        running: set[Future[TrialRecord]] = set()

        def hand_out() -> None:
            spec = next(queue, None)
            if spec is not None:
                running.add(pool.submit(run_one, spec))

        for _ in range(size):
            hand_out()
        try:
            done = 0
            while running:
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in finished:
                    running.discard(future)
                    trial = future.result()
                    record(trial)
                    done += 1
                    bar.update(done, _describe(trial))
                    hand_out()
        except KeyboardInterrupt:
            if stream is not None:
                print(
                    f"\nstopping: {len(running)} running trials finish first "
                    "(interrupt again to abandon them)",
                    file=stream,
                )
            try:
                for future in as_completed(running):
                    record(future.result())
            except KeyboardInterrupt:
                abandon = True  # the second interrupt: the running trials are redone on resume
            raise
    finally:
        close_pool(pool, abandon)


def _ray_scene(job: SceneJob) -> dict[str, bytes]:
    """A Ray task: `make_scene` in this worker's own folder; the files, by name."""
    with tempfile.TemporaryDirectory() as folder:
        family, objects, index, _, shift = job
        make_scene((family, objects, index, folder, shift))
        return {p.name: p.read_bytes() for p in Path(folder).iterdir() if p.is_file()}


def _ray_trial(
    spec: TrialSpec,
    settings: PlannerSettings,
    files: Bundle,
    scene: str,
    domain: str | None,
    plan_cache: Any,
) -> tuple[TrialRecord, str | None]:
    """A Ray task: `run_one` on the files unpacked here; the record as the driver's paths
    name it, and the failed trial's page (its text) when one was written. plan_cache: the
    driver's mirror of the plan cache (`cluster.mirror`), or None: this worker's copy of it is
    brought up to date before the trial and what the trial planned is sent back after it."""
    from dataclasses import replace

    import torch

    from p2p_tamp import cluster

    root = cluster.unpack(files)
    threads = int(cluster.ray_module().get_runtime_context().get_assigned_resources().get("CPU", 1))
    torch.set_num_threads(max(1, threads))
    here = replace(
        settings,
        model_dir=str(root / "models"),
        domain=None if domain is None else str(root / domain),
        plan_cache=str(root / "plan-cache") if settings.plan_cache is not None else None,
        views=str(root / "views") if settings.views is not None else None,
    )
    if plan_cache is not None:
        cluster.pull(plan_cache, root / "plan-cache")
    trial = run_one(replace(spec, scene=str(root / scene)), here)
    if plan_cache is not None:
        cluster.push(plan_cache, root / "plan-cache")
    page = (root / trial.view).read_text() if trial.view else None
    return replace(trial, scene=spec.scene, node=cluster.node()), page


def _bundle_for(
    specs: Sequence[TrialSpec], settings: PlannerSettings
) -> tuple[Bundle, dict[str, tuple[str, str | None]]]:
    """What the trials read, as one bundle (the checkpoints, every scene's files, the domains
    with their bindings), and per spec key its scene's and domain's names in it."""
    from p2p_tamp import cluster
    from p2p_tamp.planner.problem import domain_name_of, find_domain
    from p2p_tamp.symbolic.bindings import bindings_path_for

    sources: dict[str, Path] = {"models": Path(settings.model_dir)}
    names: dict[str, tuple[str, str | None]] = {}
    for spec in specs:
        scene = Path(spec.scene)
        folder = "scenes/" + hashlib.sha256(str(scene.resolve().parent).encode()).hexdigest()[:12]
        sources[f"{folder}/{scene.name}"] = scene
        scene_json = scene.with_suffix(".scene.json")
        if scene_json.exists():
            sources[f"{folder}/{scene_json.name}"] = scene_json
        given = scene_domain(spec, settings.domain)
        domain = Path(given) if given is not None else find_domain(scene, domain_name_of(scene))
        key = "domains/" + hashlib.sha256(str(domain.resolve()).encode()).hexdigest()[:12]
        sources[f"{key}/{domain.name}"] = domain
        if bindings_path_for(domain).exists():
            sources[f"{key}/{bindings_path_for(domain).name}"] = bindings_path_for(domain)
        names[spec.key] = (f"{folder}/{scene.name}", f"{key}/{domain.name}")
    return cluster.bundle(sources), names


def _execute_on_ray(
    pending: list[TrialSpec],
    scenes: list[SceneJob],
    settings: PlannerSettings,
    address: str,
    out: Path,
    stream: TextIO | None,
    stop_after: int | None,
    record: Any,
) -> None:
    """`_execute` on a Ray cluster: scenes, then trials, as many running as the cluster has
    CPUs; each result written as it arrives."""
    from p2p_tamp import cluster

    commit = source_commit()
    with cluster.session(address) as ray:
        if scenes:
            bar = ProgressBar(len(scenes), "scenes", stream)
            scene_task = ray.remote(num_cpus=1, max_retries=cluster.TRIES - 1)(_ray_scene)
            made = {scene_task.remote(job): job for job in scenes}
            for i, (job, files, error) in enumerate(cluster.completed(made)):
                if error:
                    raise RuntimeError(f"scene {job[0]}-{job[1]}-{job[2]}: {error}")
                folder = Path(job[3])
                for name in sorted(files, key=lambda n: n.endswith(".pddl")):  # the .pddl last
                    atomic_write_bytes(folder / name, files[name])
                bar.update(i + 1, f"{job[0]}-{job[1]}-{job[2]}")
        limit = len(pending) if stop_after is None else min(stop_after, len(pending))
        files, names = _bundle_for(pending[:limit], settings)
        shared = ray.put(files)
        # the workers share the planner's outcomes as local workers do through the folder
        cache = None if settings.plan_cache is None else Path(settings.plan_cache)
        mirror = None if cache is None else cluster.mirror(cache)
        task = ray.remote(num_cpus=1, max_retries=cluster.TRIES - 1)(_ray_trial)
        queue = iter(pending[:limit])
        running: dict[Any, TrialSpec] = {}

        def hand_out() -> None:
            spec = next(queue, None)
            if spec is not None:
                scene, domain = names[spec.key]
                running[task.remote(spec, settings, shared, scene, domain, mirror)] = spec

        for _ in range(cluster.cluster_cpus()):
            hand_out()
        bar = ProgressBar(limit, "trials", stream)
        for done, (spec, value, error) in enumerate(cluster.completed(running), 1):
            if value is None:
                trial, page = TrialRecord.failed(spec, commit, error, 0.0), None
            else:
                trial, page = value
            if page is not None:
                (out / trial.view).parent.mkdir(parents=True, exist_ok=True)
                atomic_write_bytes(out / trial.view, page.encode())
            record(trial)
            bar.update(done, _describe(trial))
            hand_out()
        if cache is not None:
            cluster.drain(mirror, cache)  # a later run, local or on Ray, starts from them


#: Seconds a terminated worker gets to exit before it is killed.
WORKER_GRACE: Final = 5.0


def close_pool(pool: ProcessPoolExecutor, abandon: bool) -> None:
    """Shut `pool` down, dropping what has not started (what finished is already recorded):
    wait for the running jobs unless `abandon`, or an interrupt lands while waiting; then the
    workers are terminated (a worker left idle without its shutdown sentinel would keep the
    interpreter from exiting)."""
    if not abandon:
        try:
            pool.shutdown(wait=True, cancel_futures=True)
            return
        except KeyboardInterrupt:
            pass  # interrupted again while the running jobs finish: abandon them
    # ProcessPoolExecutor.terminate_workers() from Python 3.14 on; 3.11 has only this.
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        process.terminate()
    # A worker's sentinel is ready once it has exited. is_alive() is not to be trusted here: the
    # pool's own thread reaps the workers it sees die, and a poll that races it reads "alive".
    deadline = time.monotonic() + WORKER_GRACE
    for process in processes:
        if not wait_ready([process.sentinel], max(0.0, deadline - time.monotonic())):
            process.kill()  # a SIGTERM that lands while a worker is still starting can be lost
            wait_ready([process.sentinel])
    pool.shutdown(wait=False, cancel_futures=True)
