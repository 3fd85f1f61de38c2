"""The symbolic benchmark catalogue: the paper's four task families as kitchen-domain problems.

`problems/{train,test}/*.pddl` are generated from here (`write_catalogue`) and a test checks the
committed files match, so the catalogue and the files cannot drift apart. Train and test problems
never share a (family, size, variant).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from p2p_tamp.symbolic.records import Fact, Goal
from p2p_tamp.symbolic.writer import problem_pddl

FAMILIES = ("packing", "retrieval", "multi-retrieval", "drawer")
_ENVIRONMENT = {"shelf_low": "fixed", "shelf_high": "fixed", "table": "fixed"}


@dataclass(frozen=True)
class CatalogueProblem:
    """One symbolic problem: file name, family, size and the PDDL text."""

    name: str
    family: str
    size: int
    text: str


def _packing(n: int, names: tuple[str, ...]) -> tuple[dict[str, str], list[Fact], Goal, str]:
    objects = {**{o: "movable" for o in names[:n]}, **_ENVIRONMENT}
    init = [Fact("hand-empty")] + [Fact("on", (o, "table")) for o in names[:n]]
    goal = Goal.of(Fact("on", (o, "shelf_low")) for o in names[:n])
    return objects, init, goal, f"Constrained packing: put {n} object(s) on the low cupboard shelf."


def _retrieval(k: int, chained: bool) -> tuple[dict[str, str], list[Fact], Goal, str]:
    blockers = [f"box_{i + 1}" for i in range(k)]
    objects = {"cup_1": "movable", **{b: "movable" for b in blockers}, **_ENVIRONMENT}
    init = [Fact("hand-empty"), Fact("on", ("cup_1", "shelf_low"))]
    init += [Fact("on", (b, "shelf_low")) for b in blockers]
    init += [Fact("blocking", (b, "cup_1")) for b in blockers]
    if chained:  # the front box also blocks the boxes behind it
        init += [Fact("blocking", (blockers[0], b)) for b in blockers[1:]]
    goal = Goal.of([Fact("on", ("cup_1", "table"))])
    return objects, init, goal, f"Constrained retrieval: cup_1 is blocked by {k} object(s)."


def _multi_retrieval(distractors: int) -> tuple[dict[str, str], list[Fact], Goal, str]:
    others = [f"box_{i + 1}" for i in range(distractors)]
    objects = {"cup_1": "movable", "bowl_1": "movable", **{o: "movable" for o in others}}
    objects.update(_ENVIRONMENT)
    init = [
        Fact("hand-empty"),
        Fact("container", ("bowl_1",)),
        Fact("on", ("bowl_1", "shelf_low")),
        Fact("inside", ("cup_1", "bowl_1")),
        Fact("blocking", ("bowl_1", "cup_1")),
    ]
    init += [Fact("on", (o, "shelf_low")) for o in others]
    init += [Fact("blocking", (o, "bowl_1")) for o in others]
    goal = Goal.of([Fact("on", ("cup_1", "table"))])
    return objects, init, goal, "Multi-object retrieval: cup_1 is inside bowl_1 in the cupboard."


def _drawer(occluders: int, bin_goal: bool) -> tuple[dict[str, str], list[Fact], Goal, str]:
    others = [f"box_{i + 1}" for i in range(occluders)]
    objects = {"cup_1": "movable", **{o: "movable" for o in others}, "table": "fixed"}
    objects["drawer_1"] = "drawer"
    init = [
        Fact("hand-empty"),
        Fact("container", ("drawer_1",)),
        Fact("closed", ("drawer_1",)),
        Fact("inside", ("cup_1", "drawer_1")),
    ]
    init += [Fact("inside", (o, "drawer_1")) for o in others]
    init += [Fact("blocking", (o, "cup_1")) for o in others]
    goal_facts = [Fact("on", ("cup_1", "table")), Fact("closed", ("drawer_1",))]
    if bin_goal:
        objects["bin_1"] = "bin"
        init.append(Fact("container", ("bin_1",)))
        goal_facts += [Fact("inside", (o, "bin_1")) for o in others]
    what = "occluded " if occluders else ""
    return objects, init, Goal.of(goal_facts), f"Drawer {what}retrieval: cup_1 is in drawer_1."


_PACKING_TEST = ("cup_1", "box_1", "box_2", "cup_2", "box_3", "box_4")
_PACKING_TRAIN = ("box_1", "cup_1", "cup_2", "box_2", "cup_3", "box_3")


def catalogue(split: str) -> list[CatalogueProblem]:
    """All problems of a split ("train" or "test")."""
    if split not in ("train", "test"):
        raise ValueError(f"unknown split {split!r}; known: train, test")
    test = split == "test"
    specs: list[tuple[str, str, int, tuple[dict[str, str], list[Fact], Goal, str]]] = []
    for n in range(1, 7):
        names = _PACKING_TEST if test else _PACKING_TRAIN
        specs.append((f"packing-{n}", "packing", n, _packing(n, names)))
    for k in range(1, 5):
        specs.append((f"retrieval-{k}", "retrieval", k, _retrieval(k, chained=not test)))
    for d in (0, 1) if test else (2,):
        specs.append((f"multi-retrieval-{d}", "multi-retrieval", d, _multi_retrieval(d)))
    for o, bin_goal in ((0, False), (1, False)) if test else ((1, True), (2, False)):
        suffix = "-bin" if bin_goal else ""
        specs.append((f"drawer-{o}{suffix}", "drawer", o, _drawer(o, bin_goal)))
    problems = []
    for name, family, size, (objects, init, goal, comment) in specs:
        text = problem_pddl(f"{name}-{split}", "kitchen", objects, init, goal, comment)
        problems.append(CatalogueProblem(name, family, size, text))
    return problems


def write_catalogue(root: Path | str) -> list[Path]:
    """Write `root/{train,test}/<name>.pddl`; returns the paths written."""
    written = []
    for split in ("train", "test"):
        folder = Path(root) / split
        folder.mkdir(parents=True, exist_ok=True)
        for problem in catalogue(split):
            path = folder / f"{problem.name}.pddl"
            path.write_text(problem.text)
            written.append(path)
    return written
