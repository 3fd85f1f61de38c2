"""The experiment suites of `p2p evaluate` (issue 17): which cells each runs, on which scenes.

A suite is a list of cells (method, proposers, family, objects, options) times N trials per
cell. Trial k of a cell with `objects = n` of `family` plans scene `<family>-<n>-<k>`: the shipped
test problem `problems/test/<family>/<family>-<n>-<k>.pddl` for k < 20, and for k ≥ 20 one drawn
from the test split's seed sequence after them (`generate_problems(family, n,
SPLIT_SEEDS["test"], 1, …, start=k)`, cached under `<out>/scenes/<family>/`), never from the
training split's. Every cell of a suite with the same family and size sees the same scenes, and
trial k the same planner seed (`trial_seed(seed, family, n, k)`), whatever the method or proposer,
so differences between cells are the methods'.

Suites:

* packing (the paper's results figure, a): success against objects 1..6, seven methods;
* proposers (e): planning time against task size on packing (1..6 objects: 2..12 actions, the
  proposers' default depth), retrieval (2..5 objects: 1..4 blockers) and drawer retrieval (1..4
  objects), each proposer alone (no fallback) offering skeletons until one
  is accepted or the timeout (`SEARCH_SKELETONS`), llm only when configured;
* feasibility (f): the pddl proposer alone with and without Blocking facts on retrieval 2..5:
  success and whether its task plan reaches the goal from the problem's true initial state;
* retrieval: retrieval-4, multi-retrieval-4 and drawer-3 with points2plans, each proposer with
  the planner's usual fallback chain;
* closed-loop: open against closed loop on packing-4 and retrieval-4 with points2plans;
* generalization (appendix table): packing-4 with every scene drawn under one shift of
  `sim.generate.GENERALIZATION_SHIFTS` (sizes, views, environments, shapes, poses; scene k is the
  test split's scene k redrawn with that one change), points2plans against points2plans-delta;
* memory (occluded retrieval): drawer-2 and drawer-3 scenes whose drawer is first opened all
  the way (unless it is) and shut with the robot watching, so its contents are hidden when
  planning starts; points2plans plans with the memory of them ("remember": the clouds last
  seen, moved by the model's predictions of those actions) or from the new observation alone
  ("re-observe": the hidden-object prior, open, look, replan);
* noise (appendix table): packing-4 with every observation's segmentation masks eroded or
  dilated (each object at random) by a kernel of 0, 5 or 10 pixels, points2plans against
  points2plans-delta;
* horizon (c–d): not trials but the model evaluation (`p2p eval-model` on a small generated
  trajectory set, beside the shipped checkpoints' `eval.json`); see `cli/evaluate.py`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Final

import numpy as np

from p2p_tamp.data.problems import CATALOGUE_COUNTS, FAMILY_SIZES
from p2p_tamp.planner.methods import method_names
from p2p_tamp.registry import Registry, named_instance
from p2p_tamp.sim.generate import GENERALIZATION_SHIFTS

#: Shipped test problems per (family, size); scenes k ≥ this are generated.
SHIPPED: Final = CATALOGUE_COUNTS["test"]
#: The methods of the packing suite (the paper's figure a): every registered one, in the
#: registry's order, which is the paper's.
PACKING_METHODS: Final = method_names()
#: Trials per cell when --trials is not given (the issue asks for ≥ 100 in the full runs).
DEFAULT_TRIALS: Final = 20
#: Entropy tag of trial seeds ("P2PE"), apart from the problem and dataset seed sequences.
TRIAL_SEED_TAG: Final = 0x50325045


@dataclass(frozen=True, order=True)
class Cell:
    """One configuration whose trials share a success rate. proposer: the label ("pddl");
    proposers: the chain the planner tries in order."""

    method: str
    proposer: str
    proposers: tuple[str, ...]
    family: str
    objects: int
    closed_loop: bool = False
    feasibility_facts: bool = True
    mask_kernel: int = 0  # segmentation noise of the planner's observations (pixels)
    clean_masks: bool = False  # the planner cleans its masks with depth (perception.cleaning)
    shift: str = ""  # a GENERALIZATION_SHIFTS name: every scene is drawn under that shift
    occlusion: str = ""  # evaluation.sweep.OCCLUSIONS: shut the drawer first, then remember or not
    search: bool = False  # the proposers' budget is SEARCH_SKELETONS, not the run's

    @property
    def key(self) -> str:
        """A stable, readable identifier (sorting, resume keys, table rows)."""
        options = self.options
        return f"{self.method}|{self.proposer}|{self.family}-{self.objects}" + (
            f"|{options}" if options else ""
        )

    @property
    def options(self) -> str:
        parts = []
        if self.closed_loop:
            parts.append("closed-loop")
        if not self.feasibility_facts:
            parts.append("no-feasibility-facts")
        if self.mask_kernel:
            parts.append(f"mask-kernel={self.mask_kernel}")
        if self.clean_masks:
            parts.append("clean-masks")
        if self.shift:
            parts.append(f"shift={self.shift}")
        if self.occlusion:
            parts.append(f"occlusion={self.occlusion}")
        if self.search:
            parts.append("search")
        if self.proposers != (self.proposer,):
            parts.append("chain=" + "+".join(self.proposers))
        return ",".join(parts)

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["proposers"] = list(self.proposers)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Cell:
        return cls(**{**data, "proposers": tuple(data["proposers"])})


@dataclass(frozen=True)
class TrialSpec:
    """One trial to run: its cell, the scene (problem file) and the planner seed."""

    suite: str
    cell: Cell
    scene: str  # the problem's .pddl path (its .scene.json beside it)
    index: int  # k of <family>-<objects>-<k>
    seed: int
    check_skeleton: bool = False  # replay the task plan from the true :init (feasibility)

    @property
    def key(self) -> str:
        return f"{self.suite}|{self.cell.key}|{self.index}"

    @property
    def shipped(self) -> bool:
        """A shipped test problem (else drawn into the run's folder)."""
        return self.index < SHIPPED and not self.cell.shift


@dataclass(frozen=True)
class SuiteOptions:
    """What a run restricts: trials per cell, the suite seed, methods / sizes / proposers (and
    the noise suite's kernels and masks) to keep (None: all), and whether the llm proposer has
    an endpoint."""

    trials: int = DEFAULT_TRIALS
    seed: int = 0
    methods: tuple[str, ...] | None = None
    objects: tuple[int, ...] | None = None
    proposers: tuple[str, ...] | None = None
    llm: bool = False
    #: the noise suite's mask kernels and masks ("given", "cleaned") to keep (None: all)
    kernels: tuple[int, ...] | None = None
    masks: tuple[str, ...] | None = None


#: The planner's default skeleton budget per proposer (`PlannerConfig.skeletons`), the suites'.
PLANNER_SKELETONS: Final = 4
#: The proposers suite's budget: in effect unbounded, so each proposer offers skeletons until
#: one is accepted, it runs dry or the plan's timeout ends it. With the planner's 4, enumerate
#: offers only its 4 shortest sequences (too short to reach a retrieval goal) and gives up in
#: seconds: its planning time would not grow with the task at all.
SEARCH_SKELETONS: Final = 100_000


@dataclass(frozen=True)
class Suite:
    """skeletons: the budget per proposer its trials run with unless `--skeletons` says."""

    name: str
    description: str
    cells: Callable[[SuiteOptions], list[Cell]]
    check_skeleton: bool = False
    skeletons: int = PLANNER_SKELETONS
    #: The planner's outcomes are shared between trials (`PlannerSettings.plan_cache`); off
    #: where planning time is what the suite measures.
    cache_plans: bool = True


def _sizes(family: str, default: Sequence[int], options: SuiteOptions) -> list[int]:
    if options.objects is None:
        return list(default)
    return [n for n in options.objects if n in FAMILY_SIZES[family]]


def _keep(names: Sequence[str], wanted: tuple[str, ...] | None) -> list[str]:
    return [n for n in names if wanted is None or n in wanted]


def _proposers(options: SuiteOptions) -> list[str]:
    """Every registered proposer (plugins too); the llm one only with an endpoint."""
    from p2p_tamp.proposers import proposer_names

    names = [n for n in proposer_names() if n != "llm"] + (["llm"] if options.llm else [])
    return _keep(names, options.proposers)


def _chain(first: str) -> tuple[str, ...]:
    from p2p_tamp.proposers.base import fallback_chain

    return fallback_chain(first)


def _packing(options: SuiteOptions) -> list[Cell]:
    return [
        Cell(method, "pddl", _chain("pddl"), "packing", n)
        for method in _keep(PACKING_METHODS, options.methods)
        for n in _sizes("packing", range(1, 7), options)
    ]


def _proposer_cells(options: SuiteOptions) -> list[Cell]:
    families = {"packing": range(1, 7), "retrieval": range(2, 6), "drawer": range(1, 5)}
    return [
        Cell(method, proposer, (proposer,), family, n)
        for method in _keep(("points2plans",), options.methods)
        for proposer in _proposers(options)
        for family, sizes in families.items()
        for n in _sizes(family, sizes, options)
    ]


def _feasibility(options: SuiteOptions) -> list[Cell]:
    proposers = _keep(["pddl"] + (["llm"] if options.llm else []), options.proposers)
    return [
        Cell(method, proposer, (proposer,), "retrieval", n, feasibility_facts=facts)
        for method in _keep(("points2plans",), options.methods)
        for proposer in proposers
        for facts in (True, False)
        for n in _sizes("retrieval", range(2, 6), options)
    ]


def _retrieval(options: SuiteOptions) -> list[Cell]:
    """Each proposer on each retrieval family; enumerate searches until the plan's timeout (its
    4 shortest sequences are too short to reach any of these goals)."""
    families = {"retrieval": (4,), "multi-retrieval": (4,), "drawer": (3,)}
    return [
        Cell(method, proposer, _chain(proposer), family, n, search=proposer == "enumerate")
        for method in _keep(("points2plans",), options.methods)
        for proposer in _proposers(options)
        for family, sizes in families.items()
        for n in _sizes(family, sizes, options)
    ]


def _closed_loop(options: SuiteOptions) -> list[Cell]:
    families = {"packing": (4,), "retrieval": (4,)}
    return [
        Cell(method, "pddl", _chain("pddl"), family, n, closed_loop=closed)
        for method in _keep(("points2plans",), options.methods)
        for family, sizes in families.items()
        for n in _sizes(family, sizes, options)
        for closed in (False, True)
    ]


#: The noise suite's segmentation-mask kernels (pixels): none, the paper's small and large.
NOISE_KERNELS: Final = (0, 5, 10)
#: Points2Plans and the baseline the paper's appendix tables compare it with.
APPENDIX_METHODS: Final = ("points2plans", "points2plans-delta")


def _appendix(option: str, values: Sequence[Any], options: SuiteOptions) -> list[Cell]:
    """The appendix tables' cells: 4-object packing, points2plans against points2plans-delta,
    one cell per value of the Cell field `option`."""
    return [
        Cell(method, "pddl", _chain("pddl"), "packing", n, **{option: value})
        for method in _keep(APPENDIX_METHODS, options.methods)
        for n in _sizes("packing", (4,), options)
        for value in values
    ]


#: The noise suite's masks: as the noise model gives them, and cleaned by the planner.
NOISE_MASKS: Final = ("given", "cleaned")


def _noise(options: SuiteOptions) -> list[Cell]:
    """The noise table's cells, each also with the planner cleaning its masks."""
    kernels = [k for k in NOISE_KERNELS if options.kernels is None or k in options.kernels]
    cells = _appendix("mask_kernel", kernels, options)
    masks = _keep(NOISE_MASKS, options.masks)
    return [replace(c, clean_masks=m == "cleaned") for m in masks for c in cells]


def _memory(options: SuiteOptions) -> list[Cell]:
    return [
        Cell(method, "pddl", _chain("pddl"), "drawer", n, occlusion=occlusion)
        for method in _keep(("points2plans",), options.methods)
        for n in _sizes("drawer", (2, 3), options)
        for occlusion in ("remember", "re-observe")
    ]


#: Entry-point group of suites from other packages (a Suite each).
PLUGIN_GROUP: Final = "p2p_tamp.suites"
SUITES: Final[Registry[Suite]] = Registry(
    "suite", PLUGIN_GROUP, named_instance(Suite, "p2p_tamp.evaluation.suites.Suite")
)
for _suite in (
    Suite("packing", "constrained packing: success against objects, every method", _packing),
    Suite(
        "proposers",
        "planning time against task size, per proposer",
        _proposer_cells,
        skeletons=SEARCH_SKELETONS,
        cache_plans=False,
    ),
    Suite(
        "feasibility",
        "pddl proposer with and without Blocking facts: success, task-plan correctness",
        _feasibility,
        check_skeleton=True,
    ),
    Suite("retrieval", "retrieval families with each proposer", _retrieval),
    Suite("closed-loop", "open against closed-loop execution", _closed_loop),
    Suite(
        "noise",
        "constrained packing under segmentation-mask noise, masks as given and cleaned",
        _noise,
    ),
    Suite(
        "generalization",
        "constrained packing in scenes unlike the training's",
        functools.partial(_appendix, "shift", tuple(GENERALIZATION_SHIFTS)),
    ),
    Suite("memory", "occluded drawer retrieval: planning from memory or re-observing", _memory),
):
    SUITES.add(_suite.name, _suite)

#: Suites that are not trial grids (handled by the command itself).
OTHER_SUITES: Final = ("horizon",)


def suite_names() -> tuple[str, ...]:
    """Every name `--suite` accepts: the trial suites and the horizon suite."""
    return (*SUITES, *OTHER_SUITES)


def check_suite(name: str) -> None:
    """ValueError naming the suite when it is unknown."""
    if name not in SUITES and name not in OTHER_SUITES:
        raise ValueError(f"unknown suite {name!r}; known: {', '.join(suite_names())}")


def skeleton_budget(suite: str, requested: int | None) -> int:
    """The skeletons per proposer a run of `suite` gives the planner: `requested` (--skeletons)
    when given, else the suite's own budget."""
    check_suite(suite)
    if requested is not None:
        return requested
    return SUITES.get(suite).skeletons if suite in SUITES else PLANNER_SKELETONS


def trial_seed(seed: int, family: str, objects: int, index: int) -> int:
    """The planner seed of trial `index` on `<family>-<objects>-<index>` under suite `seed`: the
    same for every method and proposer (a 31-bit integer)."""
    family_id = sorted(FAMILY_SIZES).index(family)
    entropy = [TRIAL_SEED_TAG, seed, family_id, objects, index]
    return int(np.random.SeedSequence(entropy).generate_state(1)[0] >> 1)


def scene_name(family: str, objects: int, index: int) -> str:
    return f"{family}-{objects}-{index}"


def scene_path(
    family: str, objects: int, index: int, problems: Path, out: Path, shift: str = ""
) -> Path:
    """Where trial `index`'s problem is: shipped (k < SHIPPED, no shift) or generated under
    `out` (a shifted one in `scenes/<family>-<shift>/`)."""
    name = scene_name(family, objects, index)
    if index < SHIPPED and not shift:
        return problems / family / f"{name}.pddl"
    return out / "scenes" / (f"{family}-{shift}" if shift else family) / f"{name}.pddl"


def trial_specs(
    suite: str, options: SuiteOptions, problems: Path | str, out: Path | str
) -> list[TrialSpec]:
    """Every trial of `suite` under `options`, ordered scene index first (an interrupted run
    has every cell on the same first scenes). Raises ValueError when nothing is left to run."""
    check_suite(suite)
    if suite not in SUITES:
        raise ValueError(f"suite {suite!r} has no trial grid")
    if options.trials < 1:
        raise ValueError(f"trials: must be at least 1, got {options.trials}")
    definition = SUITES.get(suite)
    cells = definition.cells(options)
    if not cells:
        raise ValueError(
            f"suite {suite}: no cells left after the restrictions (methods "
            f"{options.methods}, objects {options.objects}, proposers {options.proposers}, "
            f"kernels {options.kernels}, masks {options.masks})"
        )
    if suite != "noise" and (options.kernels is not None or options.masks is not None):
        raise ValueError(f"suite {suite}: --mask-kernels and --masks restrict the noise suite")
    specs = [
        TrialSpec(
            suite,
            cell,
            str(scene_path(cell.family, cell.objects, k, Path(problems), Path(out), cell.shift)),
            k,
            trial_seed(options.seed, cell.family, cell.objects, k),
            definition.check_skeleton,
        )
        for cell in cells
        for k in range(options.trials)
    ]
    return sorted(specs, key=lambda s: (s.index, s.cell.family, s.cell.objects, s.cell.key))


def scenes_used(specs: Sequence[TrialSpec]) -> list[dict[str, Any]]:
    """Per (family, objects): how many shipped and generated scenes, and where they are; a
    shifted family also says what its shift changes."""
    from p2p_tamp.sim.generate import GENERALIZATION_SHIFTS, shift_changes

    groups: dict[tuple[str, int, str], set[int]] = {}
    folders: dict[tuple[str, int, str], set[str]] = {}
    for spec in specs:
        key = (spec.cell.family, spec.cell.objects, spec.cell.shift)
        groups.setdefault(key, set()).add(spec.index)
        folders.setdefault(key, set()).add(str(Path(spec.scene).parent))
    rows = []
    for (family, objects, shift), indices in sorted(groups.items()):
        shipped = sorted(k for k in indices if k < SHIPPED and not shift)
        generated = sorted(set(indices) - set(shipped))
        rows.append(
            {
                "family": family + (f" ({shift})" if shift else ""),
                "objects": objects,
                "shipped": len(shipped),
                "generated": len(generated),
                "indices": [min(indices), max(indices)],
                "folders": sorted(folders[(family, objects, shift)]),
            }
        )
        if shift:
            rows[-1]["changes"] = shift_changes(GENERALIZATION_SHIFTS[shift])
    return rows
