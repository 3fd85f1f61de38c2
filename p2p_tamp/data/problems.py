"""Scene-backed benchmark problems: a PDDL problem plus, beside it, the scene it was derived from.

Every problem is two files, ``<name>.pddl`` and ``<name>.scene.json`` (the sim's Scene JSON). The
PDDL ``:init`` is computed from the scene's true geometry (:meth:`World.pddl_facts` plus
``hand-empty`` and ``container`` facts), so a plan found for the PDDL can be executed in a world
rebuilt from the scene and its success checked against the true state. Goals per family:

* packing: ``on(o, shelf_low)`` for every movable object;
* retrieval: ``on(target, table)``, target = the first object (the one at the back of the shelf);
* multi-retrieval: ``on(item, table)`` for the item inside the bowl (the second object);
* drawer: ``on(target, table)`` and ``closed(drawer_1)``, target = the first object (in the drawer).

Seeds. Problem ``index`` of ``(task, n_objects)`` under a run ``seed`` is drawn from
``SeedSequence([SEED_TAG, seed, family_id, n_objects, index, attempt])``; ``attempt`` counts redraws
of scenes whose problem is unsolvable. The shipped catalogue uses ``SPLIT_SEEDS`` (train 0, test 1)
as the run seed, so a train and a test problem never share a seed sequence. ``SEED_TAG`` keeps these
sequences apart from the dataset generator's ``SeedSequence([seed, shard])`` (SeedSequence pads
short entropy with zeros, so untagged sequences could coincide).

Layout of the catalogue: ``<root>/<split>/<family>/<family>-<n>-<k>.pddl`` + ``.scene.json``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Final

import numpy as np

from p2p_tamp.shipped import DOMAINS
from p2p_tamp.sim.environment import BIN, DRAWER, SHELF_HIGH, SHELF_LOW, TABLE, environment_parts
from p2p_tamp.sim.generate import TASKS, SceneShift, random_scene
from p2p_tamp.sim.geometry import CONTAINER_CLASSES
from p2p_tamp.sim.scene import Scene, load_scene
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.pddl import load_task
from p2p_tamp.symbolic.planning import solve
from p2p_tamp.symbolic.records import Fact, Goal, PlanStatus
from p2p_tamp.symbolic.writer import problem_pddl

#: The kitchen domain every benchmark problem is written for.
KITCHEN_DOMAIN: Final = DOMAINS / "kitchen.pddl"
DOMAIN_NAME: Final = "kitchen"
#: Valid object counts per family (those of :func:`p2p_tamp.sim.generate.random_scene`).
FAMILY_SIZES: Final[dict[str, range]] = {
    "packing": range(1, 7),
    "retrieval": range(2, 6),
    "multi-retrieval": range(2, 7),
    "drawer": range(1, 7),
}
#: Run seeds of the shipped splits, and problems per (family, size) in each.
SPLIT_SEEDS: Final[dict[str, int]] = {"train": 0, "test": 1}
CATALOGUE_COUNTS: Final[dict[str, int]] = {"train": 2, "test": 20}
#: First entropy word of every problem seed sequence ("P2PB").
SEED_TAG: Final = 0x50325042
#: Give up on a problem after this many unsolvable scenes in a row.
MAX_REDRAWS: Final = 50
SCENE_SUFFIX: Final = ".scene.json"
#: Decimals kept in scene files: 1 µm for lengths, well below every geometric tolerance.
_DECIMALS: Final = 6
_PLAN_TIMEOUT: Final = 60.0
_HEADER_KEYS: Final = ("family", "objects", "seed", "index", "redraws")


@dataclass(frozen=True)
class BenchmarkProblem:
    """One written problem: where its files are and how it was drawn.

    ``redraws``: scenes drawn before this one whose problem was unsolvable (discarded).
    """

    name: str
    family: str
    n_objects: int
    seed: int
    index: int
    redraws: int
    pddl_path: Path
    scene_path: Path


def problem_seed(seed: int, task: str, n_objects: int, index: int, attempt: int = 0) -> int:
    """The integer seed of scene draw ``attempt`` of problem ``index`` (see the module docstring)."""
    family_id = _family_id(task)
    entropy = [SEED_TAG, seed, family_id, n_objects, index, attempt]
    return int(np.random.SeedSequence(entropy).generate_state(2, np.uint64)[0])


def _family_id(task: str) -> int:
    if task not in FAMILY_SIZES:
        raise ValueError(f"unknown task {task!r}; known: {', '.join(TASKS)}")
    return TASKS.index(task)


def scene_path_for(problem_path: str | Path) -> Path:
    """``x/name.pddl`` → ``x/name.scene.json``."""
    path = Path(problem_path)
    return path.with_name(path.name.removesuffix(".pddl") + SCENE_SUFFIX)


def load_problem_scene(path: str | Path) -> Scene:
    """The scene of a problem: ``path`` is a ``.scene.json`` or a ``.pddl`` with one beside it.

    Raises :class:`~p2p_tamp.sim.scene.SceneError` naming the file (and the entry) when the scene
    is missing or invalid.
    """
    path = Path(path)
    return load_scene(path if path.name.endswith(SCENE_SUFFIX) else scene_path_for(path))


def pddl_objects(scene: Scene) -> dict[str, str]:
    """PDDL object name → type: movables, then the environment parts that facts can name."""
    objects = {obj.name: "movable" for obj in scene.objects}
    types = {DRAWER: "drawer", BIN: "bin", SHELF_LOW: "fixed", SHELF_HIGH: "fixed", TABLE: "fixed"}
    for part in environment_parts(scene.environment):
        if part.name in types:
            objects[part.name] = types[part.name]
    return objects


def init_facts(world: World) -> list[Fact]:
    """The initial state of ``world``: its true PDDL facts, ``hand-empty`` and ``container``s."""
    facts = list(world.pddl_facts())
    facts.append(Fact("hand-empty"))
    scene = world.scene
    containers = [o.name for o in scene.objects if o.cls in CONTAINER_CLASSES]
    containers += [n for n in pddl_objects(scene) if n in (DRAWER, BIN)]
    facts += [Fact("container", (name,)) for name in containers]
    return sorted(set(facts))


def family_goal(scene: Scene, family: str) -> Goal:
    """The benchmark goal of ``family`` for ``scene`` (object roles follow the sim generator)."""
    _family_id(family)  # an unknown family fails with the known names
    names = [o.name for o in scene.objects]
    if family == "packing":
        return Goal.of(Fact("on", (n, SHELF_LOW)) for n in names)
    if family == "retrieval":
        return Goal.of([Fact("on", (names[0], TABLE))])
    if family == "multi-retrieval":
        bowl, item = scene.objects[0], scene.objects[1]
        if bowl.cls not in CONTAINER_CLASSES:
            raise ValueError(f"{scene.name}: multi-retrieval needs a bowl first, got {bowl.name}")
        return Goal.of([Fact("on", (item.name, TABLE))])
    # drawer: the target starts in the drawer; leave the drawer closed.
    return Goal.of([Fact("on", (names[0], TABLE)), Fact("closed", (DRAWER,))])


def pddl_from_scene(scene: Scene, family: str, name: str, comment: str = "") -> str:
    """PDDL problem text for ``scene`` under ``family``'s goal, init from the true geometry."""
    with World(scene) as world:
        init = init_facts(world)
    return problem_pddl(
        name, DOMAIN_NAME, pddl_objects(scene), init, family_goal(scene, family), comment
    )


def _header(problem: BenchmarkProblem) -> str:
    values = {
        "family": problem.family,
        "objects": problem.n_objects,
        "seed": problem.seed,
        "index": problem.index,
        "redraws": problem.redraws,
    }
    lines = ["p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry"]
    lines += [f"{key}: {values[key]}" for key in _HEADER_KEYS]
    lines.append(f"scene: {problem.scene_path.name}")
    return "\n".join(lines)


def read_header(pddl_path: str | Path) -> dict[str, str]:
    """The ``; key: value`` lines at the top of a problem file written here."""
    header: dict[str, str] = {}
    for line in Path(pddl_path).read_text().splitlines():
        if not line.startswith(";"):
            break
        key, sep, value = line[1:].strip().partition(": ")
        if sep and key in (*_HEADER_KEYS, "scene"):
            header[key] = value
    return header


def regenerate_pddl(pddl_path: str | Path) -> str:
    """What :func:`make_problems` would write for this problem, derived from its scene file.

    The family and provenance come from the file's header; everything else from the scene.
    """
    path = Path(pddl_path)
    header = read_header(path)
    if "family" not in header:
        raise ValueError(f"{path}: no '; family: ...' header; not written by make_problems")
    record = BenchmarkProblem(
        path.name.removesuffix(".pddl"),
        header["family"],
        int(header["objects"]),
        int(header["seed"]),
        int(header["index"]),
        int(header["redraws"]),
        path,
        scene_path_for(path),
    )
    return pddl_from_scene(load_problem_scene(path), record.family, record.name, _header(record))


def _compact_scene_json(scene: Scene) -> str:
    """Scene JSON (the sim's format) rounded to µm, one object per line: a few KB per scene."""
    data = _rounded(json.loads(scene.to_json()))
    head = {k: v for k, v in data.items() if k != "objects"}
    lines = [json.dumps(o, separators=(",", ":")) for o in data["objects"]]
    body = json.dumps(head, separators=(",", ":"))
    return body[:-1] + ',"objects":[\n' + ",\n".join(lines) + "\n]}\n"


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return round(value, _DECIMALS)
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


def _observable_at_rest(scene_path: Path) -> bool:
    """The camera sees every object except those shut in a closed drawer (a planner works from
    what it sees; a drawer opened so little that its contents stay out of sight has no solution
    from point clouds), and no object falls, tips or slides when the scene is left alone (a mesh
    balanced on an edge would tip whatever a planner did, and execution would blame the plan)."""
    with World(load_scene(scene_path)) as world:
        facts = set(world.pddl_facts())
        clouds = world.observe(np.random.default_rng(0), on_empty="flag")
        shut = {f.args[0] for f in facts if f.predicate == "closed"}
        movable = {o.name for o in world.scene.objects}
        for name, seen in zip(clouds.names, clouds.valid, strict=True):
            in_shut = any(Fact("inside", (name, d)) in facts for d in shut)
            if name in movable and not seen and not in_shut:
                return False
        return not world.unsettled()


def _solvable(pddl_path: Path, domain: Path) -> bool:
    result = solve(load_task(domain, pddl_path), "fast-downward", timeout=_PLAN_TIMEOUT)
    if result.status is PlanStatus.ERROR:
        raise RuntimeError(f"{pddl_path}: planner error: {result.message}")
    return result.status is PlanStatus.SOLVED and result.valid is True


def generate_problems(
    task: str,
    n_objects: int,
    seed: int,
    count: int,
    out_dir: str | Path,
    *,
    domain: str | Path = KITCHEN_DOMAIN,
    start: int = 0,
    shift: SceneShift | None = None,
) -> list[BenchmarkProblem]:
    """Write ``count`` solvable problems ``<task>-<n_objects>-<k>`` (k = start…start+count−1) to
    ``out_dir``.

    ``start`` continues a seed sequence past the problems already drawn from it: with the test
    split's seed (``SPLIT_SEEDS["test"]``) and ``start=20``, the held-out problems after the
    shipped 20 (the experiment suites draw their extra scenes so, never from the training seed).
    ``shift``: draw each scene away from the training distribution (packing; see SceneShift).

    Each scene is written, read back (so the facts come from exactly what is on disk), observed
    and settled in the simulator, turned into PDDL and solved with Fast Downward; one with an
    object the camera cannot see (outside a closed drawer), not at rest (an object falls, tips
    or slides by itself) or unsolvable is discarded and redrawn with the next attempt's seed,
    and counted in :attr:`BenchmarkProblem.redraws`.
    """
    _family_id(task)
    if n_objects not in FAMILY_SIZES[task]:
        sizes = FAMILY_SIZES[task]
        raise ValueError(f"{task}: n_objects must be in [{sizes[0]}, {sizes[-1]}], got {n_objects}")
    if count < 1:
        raise ValueError(f"count must be positive, got {count}")
    if start < 0:
        raise ValueError(f"start must be at least 0, got {start}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for index in range(start, start + count):
        name = f"{task}-{n_objects}-{index}"
        pddl_path = out / f"{name}.pddl"
        for attempt in range(MAX_REDRAWS + 1):
            rng = np.random.default_rng(problem_seed(seed, task, n_objects, index, attempt))
            record = BenchmarkProblem(
                name, task, n_objects, seed, index, attempt, pddl_path, scene_path_for(pddl_path)
            )
            scene = random_scene(task, n_objects, rng, shift)
            record.scene_path.write_text(_compact_scene_json(replace(scene, name=name)))
            text = pddl_from_scene(load_scene(record.scene_path), task, name, _header(record))
            pddl_path.write_text(text)
            if _observable_at_rest(record.scene_path) and _solvable(pddl_path, Path(domain)):
                written.append(record)
                break
        else:
            raise ValueError(f"{name}: no solvable scene in {MAX_REDRAWS + 1} draws")
    return written


def make_problems(
    task: str,
    n_objects: int,
    seed: int,
    count: int = 1,
    out_dir: str | Path = ".",
    shift: SceneShift | None = None,
) -> list[Path]:
    """Write ``count`` scene-backed problems of ``task`` with ``n_objects`` objects; return the
    ``.pddl`` paths (each has its ``.scene.json`` beside it). See :func:`generate_problems`."""
    problems = generate_problems(task, n_objects, seed, count, out_dir, shift=shift)
    return [p.pddl_path for p in problems]


def write_benchmark(root: str | Path) -> list[BenchmarkProblem]:
    """Regenerate the shipped catalogue under ``root`` (``<root>/<split>/<family>/``).

    Deterministic: the same files every run. Files of the catalogue layout not regenerated are
    left alone; the caller clears stale ones.
    """
    written = []
    for split, seed in SPLIT_SEEDS.items():
        for task, sizes in FAMILY_SIZES.items():
            for n in sizes:
                out = Path(root) / split / task
                written += generate_problems(task, n, seed, CATALOGUE_COUNTS[split], out)
    return written
