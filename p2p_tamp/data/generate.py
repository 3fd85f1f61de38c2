"""Dataset generation: random single-step primitive executions (the paper's training data) and
multi-step trajectories (for the horizon experiments), in parallel worker processes.

Each shard is an independent job whose seed derives from the run seed and the shard index, so the
data does not depend on the number of workers or the order shards finish, and a resumed run writes
the same shards a complete run would have.

As in the authors' release, a step is dropped when the moved object ended farther than `MAX_SLIP`
from where it was commanded (it fell or was pushed), and a state is unusable when a segment has no
visible points (nothing to encode, e.g. inside a closed drawer); the manifest counts both.
"""

from __future__ import annotations

import math
import multiprocessing
import sys
from collections.abc import Callable, Generator, Iterator
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Final, TextIO

import numpy as np

from p2p_tamp.data.policy import PRIMITIVE_WEIGHTS, probe_placement, random_action
from p2p_tamp.data.shards import (
    SCHEMA_VERSION,
    Manifest,
    ShardError,
    ShardInfo,
    load_shard,
    read_manifest,
    shard_name,
    write_manifest,
    write_shard,
)
from p2p_tamp.files import atomic_write_bytes
from p2p_tamp.processes import die_with_parent
from p2p_tamp.progress import ProgressBar
from p2p_tamp.sim.execution import PrimitiveResult
from p2p_tamp.sim.generate import TASKS, random_scene
from p2p_tamp.sim.world import World
from p2p_tamp.translate import encode_action, pad_slots
from p2p_tamp.vocabulary import MAX_OBJECTS, PENETRATION_TOLERANCE, PlanStep

#: Drop a step when the moved object's xy ends farther than this from the command (m).
MAX_SLIP: Final = 0.03
#: Random steps taken in one scene before a fresh scene is drawn (keeps scenes diverse).
STEPS_PER_SCENE: Final = 6
#: Movable-object counts drawn per task (the simulator's valid ranges).
OBJECT_COUNTS: Final = {
    "packing": (1, 6),
    "retrieval": (2, 5),
    "multi-retrieval": (2, 6),
    "drawer": (1, 6),
}
TASK_CHOICES: Final = (*TASKS, "mixed")


@dataclass(frozen=True)
class GenerateConfig:
    """What to generate. horizon 0: single-step transitions; H ≥ 1: trajectories of H steps.

    `transitions` counts records: transitions, or trajectories when horizon ≥ 1.
    """

    task: str = "mixed"
    transitions: int = 1000
    workers: int = 2
    seed: int = 0
    shard_size: int = 200
    horizon: int = 0
    mask_kernel: int = 0  # segmentation noise by erosion/dilation: 0 (none), 5 or 10 pixels
    depth_noise_std: float = 0.0  # metres
    #: Overrides of the random policy's primitive weights (data.policy.PRIMITIVE_WEIGHTS), e.g.
    #: (("open", 0.4), ("close", 0.4)) for a dataset rich in drawer motions.
    primitive_weights: tuple[tuple[str, float], ...] = ()
    #: ≥ 1: a placements dataset instead (`data.shards.PLACEMENT_KEYS`): this many
    #: pick-and-place probes (`data.policy.probe_placement`) per observed state; `transitions`
    #: counts the probes.
    probes: int = 0

    def __post_init__(self) -> None:
        if self.task not in TASK_CHOICES:
            raise ValueError(f"task: unknown {self.task!r}; known: {', '.join(TASK_CHOICES)}")
        for key in ("transitions", "workers", "shard_size"):
            if getattr(self, key) < 1:
                raise ValueError(f"{key}: must be at least 1, got {getattr(self, key)}")
        if not 0 <= self.horizon <= 16:
            raise ValueError(f"horizon: must be in 0..16, got {self.horizon}")
        if not 0 <= self.probes <= 64:
            raise ValueError(f"probes: must be in 0..64, got {self.probes}")
        if self.probes and self.horizon:
            raise ValueError("probes: a placements dataset has no horizon; leave horizon at 0")
        if self.mask_kernel not in (0, 5, 10):
            raise ValueError(f"mask_kernel: must be 0, 5 or 10, got {self.mask_kernel}")
        if self.depth_noise_std < 0:
            raise ValueError(f"depth_noise_std: must be ≥ 0, got {self.depth_noise_std}")
        for name, weight in self.primitive_weights:
            if name not in PRIMITIVE_WEIGHTS:
                known = ", ".join(PRIMITIVE_WEIGHTS)
                raise ValueError(f"primitive_weights: unknown primitive {name!r}; known: {known}")
            if not (math.isfinite(weight) and weight >= 0):
                raise ValueError(f"primitive_weights: {name} must be finite and ≥ 0, got {weight}")
        if self.weights["pick_and_place"] <= 0:
            raise ValueError(
                "primitive_weights: pick_and_place must be positive (every scene has it)"
            )

    @property
    def weights(self) -> dict[str, float]:
        """Every primitive's weight in the random policy, overrides applied."""
        return {**PRIMITIVE_WEIGHTS, **dict(self.primitive_weights)}

    @property
    def kind(self) -> str:
        if self.probes:
            return "placements"
        return "trajectories" if self.horizon else "transitions"

    def settings(self) -> dict[str, object]:
        """The settings that a resumed run must share with the run it continues."""
        keys = ("kind", "task", "seed", "shard_size", "horizon", "mask_kernel", "depth_noise_std")
        values = {**asdict(self), "kind": self.kind}
        settings = {k: values[k] for k in keys}
        if self.primitive_weights:  # absent by default, so older manifests still resume
            settings["primitive_weights"] = self.weights
        if self.probes:
            settings["probes"] = self.probes
        return settings

    def shard_counts(self) -> list[int]:
        full, rest = divmod(self.transitions, self.shard_size)
        return [self.shard_size] * full + ([rest] if rest else [])


def shard_seed(seed: int, index: int) -> int:
    """An independent per-shard seed from the run seed and the shard index."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


@dataclass(frozen=True)
class _State:
    """One observed state padded to MAX_OBJECTS slots."""

    points: np.ndarray  # (M, 128, 3) float32
    positions: np.ndarray  # (M, 3) float32
    unary: np.ndarray  # (M, 3) float32
    spatial: np.ndarray  # (M, M, 9) float32
    feasibility: np.ndarray  # (M, M, 2) float32
    boxes: np.ndarray  # (M, 2, 3) float32 exact AABB corners (lower, upper), world frame


def _observe(world: World, rng: np.random.Generator, config: GenerateConfig) -> _State | None:
    """The current state, or None when some segment has no visible points."""
    clouds = world.observe(
        rng, mask_kernel=config.mask_kernel, depth_noise_std=config.depth_noise_std, on_empty="flag"
    )
    if not bool(np.all(clouds.valid)):
        return None
    rel = world.ground_truth()
    lower, upper = world.aabbs()
    f32 = np.float32
    return _State(
        pad_slots(clouds.points.astype(f32), (0,)),
        pad_slots(world.poses()[:, :3].astype(f32), (0,)),
        pad_slots(rel.unary.astype(f32), (0,)),
        pad_slots(rel.spatial.astype(f32), (0, 1)),
        pad_slots(rel.feasibility.astype(f32), (0, 1)),
        pad_slots(np.stack([lower, upper], 1).astype(f32), (0,)),
    )


@dataclass(frozen=True)
class _Step:
    """One executed action as stored: the translator's slot rows and whether it settled stably."""

    primitive: int
    moved: int
    surface: int
    params: np.ndarray  # (MAX_PARAMETERS,) float32
    stable: bool
    overlap: np.ndarray  # (M, M) float32 overlap (m) between segments right after the teleport


def _encode(names: tuple[str, ...], action: PlanStep, result: PrimitiveResult) -> _Step:
    row = encode_action(names, action.primitive, action.object, action.target, action.params)
    overlap = pad_slots(result.overlaps, (0, 1))
    return _Step(row.primitive, row.moved, row.surface, row.params, result.stable, overlap)


@dataclass(frozen=True)
class _Chain:
    """H consecutive kept steps in one scene: H+1 states and H actions."""

    names: tuple[str, ...]
    states: tuple[_State, ...]
    actions: tuple[_Step, ...]


def _worlds(config: GenerateConfig, rng: np.random.Generator) -> Generator[World, None, None]:
    """One world, reset to a fresh random scene of `config.task` at every next(); closed when
    the generator is."""
    world: World | None = None
    try:
        while True:
            task = config.task if config.task != "mixed" else TASKS[int(rng.integers(len(TASKS)))]
            lo, hi = OBJECT_COUNTS[task]
            scene = random_scene(task, int(rng.integers(lo, hi + 1)), rng)
            if world is None:
                world = World(scene, validate=False)  # random_scene validated it
            else:
                world.reset(scene, validate=False)
            yield world
    finally:
        if world is not None:
            world.close()


def _chains(
    config: GenerateConfig, rng: np.random.Generator, count: int, stats: dict[str, int]
) -> Iterator[_Chain]:
    """Yield `count` chains of max(horizon, 1) consecutive kept steps."""
    length = max(config.horizon, 1)
    weights = config.weights
    produced = 0
    worlds = _worlds(config, rng)
    try:
        while produced < count:
            world = next(worlds)
            names = world.object_names
            states: list[_State] = []
            actions: list[_Step] = []
            state = _observe(world, rng, config)
            for _ in range(max(STEPS_PER_SCENE, length)):
                if state is None:
                    stats["hidden"] += 1
                    break
                action = random_action(world, rng, weights)
                result = world.apply_action(action)
                stats["attempted"] += 1
                slip = float(np.hypot(*np.subtract(result.achieved[:2], result.commanded[:2])))
                if action.primitive in ("pick_and_place", "pick_and_toss") and slip > MAX_SLIP:
                    stats["slipped"] += 1
                    break
                after = _observe(world, rng, config)
                if after is None:
                    stats["hidden"] += 1
                    break
                states.append(state)
                actions.append(_encode(names, action, result))
                stats["unstable"] += int(not result.stable)
                state = after
                if len(actions) == length:
                    yield _Chain(names, (*states, state), tuple(actions))
                    produced += 1
                    states, actions = [], []
                    if produced >= count:
                        break
    finally:
        worlds.close()


def _placements(
    config: GenerateConfig, rng: np.random.Generator, count: int, stats: dict[str, int]
) -> Iterator[tuple[tuple[str, ...], _State, _Step]]:
    """Yield `count` probes: `config.probes` placements judged per observed state
    (`World.probe`), then a random action executed to reach the next state of the scene."""
    produced = 0
    worlds = _worlds(config, rng)
    try:
        while produced < count:
            world = next(worlds)
            names = world.object_names
            for _ in range(STEPS_PER_SCENE):
                state = _observe(world, rng, config)
                if state is None:
                    stats["hidden"] += 1
                    break
                for _ in range(min(config.probes, count - produced)):
                    action = probe_placement(world, rng)
                    overlaps = world.probe(action)
                    row = encode_action(
                        names, action.primitive, action.object, action.target, action.params
                    )
                    stats["attempted"] += 1
                    stats["interpenetrating"] += int(overlaps.max() > PENETRATION_TOLERANCE)
                    overlap = pad_slots(overlaps, (0, 1))
                    step = _Step(row.primitive, row.moved, row.surface, row.params, True, overlap)
                    yield names, state, step
                    produced += 1
                if produced >= count:
                    break
                world.apply_action(random_action(world, rng, config.weights))
    finally:
        worlds.close()


def _names_row(names: tuple[str, ...]) -> np.ndarray:
    return np.array(list(names) + [""] * (MAX_OBJECTS - len(names)), dtype="<U24")


def generate_shard(
    config: GenerateConfig, index: int, count: int
) -> tuple[dict[str, np.ndarray], dict[str, int]]:
    """One shard's arrays (`count` records, deterministic in (seed, index)) and its drop counts."""
    rng = np.random.default_rng(shard_seed(config.seed, index))
    stats = {"attempted": 0, "slipped": 0, "hidden": 0, "unstable": 0}
    if config.probes:
        stats["interpenetrating"] = 0
        arrays = _placement_arrays(list(_placements(config, rng, count, stats)))
        stats["kept"] = count
        return arrays, stats
    chains = list(_chains(config, rng, count, stats))
    mask = np.stack([np.arange(MAX_OBJECTS) < len(c.names) for c in chains])
    names = np.stack([_names_row(c.names) for c in chains])

    def per_state(field: str, steps: slice) -> np.ndarray:
        return np.stack([np.stack([getattr(s, field) for s in c.states[steps]]) for c in chains])

    def per_action(field: str) -> np.ndarray:
        return np.stack([np.stack([getattr(a, field) for a in c.actions]) for c in chains])

    if config.horizon == 0:
        arrays = {"mask": mask, "names": names}
        for field in ("points", "positions", "unary", "spatial", "feasibility", "boxes"):
            arrays[f"{field}_t"] = per_state(field, slice(0, 1))[:, 0]
            arrays[f"{field}_t1"] = per_state(field, slice(1, 2))[:, 0]
        for field in ("primitive", "moved", "surface", "params", "stable", "overlap"):
            arrays[field] = per_action(field)[:, 0]
    else:
        arrays = {"mask": mask, "names": names}
        for field in ("points", "positions", "unary", "spatial", "feasibility", "boxes"):
            arrays[field] = per_state(field, slice(None))
        for field in ("primitive", "moved", "surface", "params", "stable", "overlap"):
            arrays[field] = per_action(field)
    for key in ("primitive", "moved", "surface"):
        arrays[key] = arrays[key].astype(np.int64)
    stats["kept"] = count * max(config.horizon, 1)
    return arrays, stats


def _placement_arrays(
    probes: list[tuple[tuple[str, ...], _State, _Step]],
) -> dict[str, np.ndarray]:
    """A placements shard's arrays (`data.shards.PLACEMENT_KEYS`) from its probes."""
    arrays = {
        "mask": np.stack([np.arange(MAX_OBJECTS) < len(names) for names, _, _ in probes]),
        "names": np.stack([_names_row(names) for names, _, _ in probes]),
    }
    for field in ("points", "positions", "unary", "spatial", "boxes"):
        arrays[field] = np.stack([getattr(state, field) for _, state, _ in probes])
    for field in ("primitive", "moved", "surface", "params", "overlap"):
        arrays[field] = np.stack([getattr(step, field) for _, _, step in probes])
    for key in ("primitive", "moved", "surface"):
        arrays[key] = arrays[key].astype(np.int64)
    return arrays


def _work(job: tuple[GenerateConfig, Path, int, int]) -> ShardInfo:
    config, out, index, count = job
    arrays, stats = generate_shard(config, index, count)
    info = write_shard(out, index, arrays, shard_seed(config.seed, index), config.kind)
    return ShardInfo(info.file, info.count, info.sha256, info.seed, stats)


def generate(
    config: GenerateConfig,
    out: Path | str,
    resume: bool = False,
    stream: TextIO | None = sys.stderr,
    ray: str | None = None,
) -> Manifest:
    """Generate a dataset into `out` (manifest + shards); with `resume`, continue a killed run.
    ray: a cluster's address (`cluster.connect`): the shards are Ray tasks instead of
    `config.workers` local processes, each shard's file sent back and written here.

    Raises ValueError when `out` already holds a different dataset or, without `resume`, any data.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    done: dict[str, ShardInfo] = {}
    if (out / "manifest.json").exists():
        if not resume:
            raise ValueError(f"{out} already holds a dataset; pass --resume to continue it")
        previous = read_manifest(out)
        ours = {**config.settings(), "transitions": config.transitions}
        theirs = {**previous.settings, "transitions": previous.transitions}
        if ours != theirs:
            diff = ", ".join(
                f"{k}: {theirs.get(k)!r} → {v!r}" for k, v in ours.items() if theirs.get(k) != v
            )
            raise ValueError(f"{out}: cannot resume a dataset made with other settings ({diff})")
        for info in previous.shards:
            try:
                load_shard(out, info, previous.kind)
                done[info.file] = info
            except ShardError:
                pass  # regenerate it
    for tmp in (*out.glob("shard-*.npz.tmp"), *out.glob("manifest.json.tmp")):
        tmp.unlink()  # what was in flight when a previous run was killed
    counts = config.shard_counts()
    jobs = [(config, out, i, n) for i, n in enumerate(counts) if shard_name(i) not in done]
    manifest = Manifest(
        SCHEMA_VERSION,
        config.kind,
        config.task,
        config.seed,
        config.transitions,
        config.shard_size,
        config.settings(),
        tuple(sorted(done.values(), key=lambda s: s.file)),
    )
    write_manifest(out, manifest)
    bar = ProgressBar(config.transitions, f"generate {config.kind}", stream)
    bar.update(manifest.written, f"({len(jobs)} shards to go)")
    if not jobs:
        return manifest

    def finished(info: ShardInfo) -> None:
        nonlocal manifest
        done[info.file] = info
        manifest = replace(manifest, shards=tuple(sorted(done.values(), key=lambda s: s.file)))
        write_manifest(out, manifest)
        bar.update(manifest.written, f"shard {info.file}")

    if ray is not None:
        _generate_on_ray(jobs, ray, finished)
        return manifest
    context = multiprocessing.get_context("spawn")  # each worker builds its own PyBullet client
    workers = min(config.workers, len(jobs))
    with context.Pool(workers, die_with_parent) as pool:
        for info in pool.imap_unordered(_work, jobs):
            finished(info)
    return manifest


def _ray_shard(job: tuple[GenerateConfig, Path, int, int]) -> tuple[ShardInfo, bytes]:
    """A Ray task: one shard, written in this worker's own folder; its entry and its bytes."""
    import tempfile

    config, _, index, count = job
    with tempfile.TemporaryDirectory() as folder:
        info = _work((config, Path(folder), index, count))
        return info, (Path(folder) / info.file).read_bytes()


def _generate_on_ray(
    jobs: list[tuple[GenerateConfig, Path, int, int]],
    address: str,
    finished: Callable[[ShardInfo], None],
) -> None:
    """The shards as Ray tasks; each written here (atomically) as it arrives, then `finished`."""
    from p2p_tamp import cluster

    with cluster.session(address) as ray:
        task = ray.remote(num_cpus=1, max_retries=cluster.TRIES - 1)(_ray_shard)
        running = {task.remote(job): job for job in jobs}
        for (_, out, index, _), value, error in cluster.completed(running):
            if error:
                raise RuntimeError(f"shard {index}: {error}; --resume makes the shards missing")
            info, data = value
            atomic_write_bytes(out / info.file, data)
            finished(info)
