"""Scene-backed benchmark problems: init from geometry, split seeds, solvability, reproducibility."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from p2p_tamp.data.problems import (
    CATALOGUE_COUNTS,
    FAMILY_SIZES,
    KITCHEN_DOMAIN,
    SPLIT_SEEDS,
    generate_problems,
    init_facts,
    load_problem_scene,
    make_problems,
    problem_seed,
    read_header,
    regenerate_pddl,
    scene_path_for,
)
from p2p_tamp.sim.generate import random_scene
from p2p_tamp.sim.scene import SceneError
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.pddl import load_task
from p2p_tamp.symbolic.planning import solve
from p2p_tamp.symbolic.records import Fact, PlanStatus
from tests.conftest import PROBLEMS


def _catalogue_seeds(split: str, attempts: int) -> set[int]:
    seed = SPLIT_SEEDS[split]
    return {
        problem_seed(seed, task, n, k, a)
        for task, sizes in FAMILY_SIZES.items()
        for n in sizes
        for k in range(CATALOGUE_COUNTS["test"])
        for a in range(attempts)
    }


def test_train_and_test_seeds_are_disjoint() -> None:
    # Every draw either split could make (first 5 attempts, test-sized counts), none shared.
    train, test = _catalogue_seeds("train", 5), _catalogue_seeds("test", 5)
    assert len(train) == len(test) == 21 * 20 * 5
    assert not train & test
    assert SPLIT_SEEDS["train"] != SPLIT_SEEDS["test"]


def test_seed_depends_on_every_coordinate() -> None:
    base = problem_seed(1, "retrieval", 3, 0, 0)
    assert base == problem_seed(1, "retrieval", 3, 0, 0)
    others = [
        problem_seed(0, "retrieval", 3, 0, 0),
        problem_seed(1, "packing", 3, 0, 0),
        problem_seed(1, "retrieval", 4, 0, 0),
        problem_seed(1, "retrieval", 3, 1, 0),
        problem_seed(1, "retrieval", 3, 0, 1),
    ]
    assert base not in others and len(set(others)) == len(others)


def test_bad_arguments_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="known: packing"):
        make_problems("stacking", 2, 0, 1, tmp_path)
    with pytest.raises(ValueError, match="n_objects"):
        make_problems("retrieval", 1, 0, 1, tmp_path)
    with pytest.raises(ValueError, match="count"):
        make_problems("packing", 2, 0, 0, tmp_path)


@pytest.mark.sim
@pytest.mark.parametrize("task", sorted(FAMILY_SIZES))
def test_init_is_the_worlds_true_facts(task: str) -> None:
    scene = random_scene(task, 3, np.random.default_rng(11))
    with World(scene) as world:
        facts = set(init_facts(world))
        true = set(world.pddl_facts())
    assert true <= facts
    containers = {f.args[0] for f in facts if f.predicate == "container"}
    extra = facts - true
    assert extra == {Fact("hand-empty")} | {Fact("container", (c,)) for c in containers}
    expected = {o.name for o in scene.objects if o.cls == "bowl"}
    if scene.environment.cabinet is not None:
        expected.add("drawer_1")
    if scene.environment.bin is not None:
        expected.add("bin_1")
    assert containers == expected


@pytest.mark.sim
def test_generated_problem_parses_is_solved_and_regenerates(tmp_path: Path) -> None:
    (path,) = make_problems("retrieval", 3, 7, 1, tmp_path)
    assert path == tmp_path / "retrieval-3-0.pddl"
    scene = load_problem_scene(path)
    assert scene_path_for(path).is_file() and scene.name == "retrieval-3-0"
    task = load_task(KITCHEN_DOMAIN, path)
    target = scene.objects[0].name
    assert task.goal().facts == {Fact("on", (target, "table"))}
    assert Fact("on", (target, "shelf_low")) in task.initial_state().facts
    assert any(
        f.predicate == "blocking" and f.args[1] == target for f in task.initial_state().facts
    )
    result = solve(task, "pyperplan", timeout=60)
    assert result.status is PlanStatus.SOLVED and result.valid
    assert read_header(path)["seed"] == "7"
    assert regenerate_pddl(path) == path.read_text()
    # The same arguments write the same files.
    again = generate_problems("retrieval", 3, 7, 1, tmp_path / "again")[0]
    assert again.pddl_path.read_text() == path.read_text()
    assert again.scene_path.read_text() == scene_path_for(path).read_text()


@pytest.mark.sim
@pytest.mark.parametrize("family", sorted(FAMILY_SIZES))
def test_committed_train_problems_regenerate_from_their_scenes(family: str) -> None:
    path = sorted((PROBLEMS / "train" / family).glob("*.pddl"))[-1]
    assert regenerate_pddl(path) == path.read_text()


def test_committed_catalogue_is_complete_and_small() -> None:
    for split, count in CATALOGUE_COUNTS.items():
        for family, sizes in FAMILY_SIZES.items():
            names = {p.name for p in (PROBLEMS / split / family).glob("*.pddl")}
            assert names == {f"{family}-{n}-{k}.pddl" for n in sizes for k in range(count)}
    for scene in PROBLEMS.glob("*/*/*.scene.json"):
        assert scene.stat().st_size < 4096, scene


def _scene_beside(tmp_path: Path, edit: str) -> Path:
    data = next(
        d
        for d in (json.loads(p.read_text()) for p in sorted(PROBLEMS.glob("train/*/*.scene.json")))
        if len(d["objects"]) > 1
    )
    if edit == "class":
        data["objects"][0]["class"] = "banana"
    elif edit == "size":
        data["objects"][0]["size"][2] = 0.0
    elif edit == "overlap":
        data["objects"][1]["position"] = data["objects"][0]["position"]
    elif edit == "camera":
        del data["camera"]
    (tmp_path / "bad.scene.json").write_text(json.dumps(data))
    (tmp_path / "bad.pddl").write_text("")
    return tmp_path / "bad.pddl"


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        ("class", "unknown object class 'banana'"),
        ("size", "size must be positive"),
        ("overlap", "overlaps"),
        ("camera", "camera: missing"),
    ],
)
def test_bad_scene_beside_a_problem_names_file_and_entry(
    tmp_path: Path, edit: str, needle: str
) -> None:
    path = _scene_beside(tmp_path, edit)
    with pytest.raises(SceneError) as info:
        load_problem_scene(path)
    message = str(info.value)
    assert message.startswith(str(tmp_path / "bad.scene.json") + ": ")
    entry = {"class": "objects[0] (", "size": "objects[0] (", "overlap": "objects[1] ("}
    assert entry.get(edit, "camera") in message
    assert needle in message


def test_missing_scene_is_a_scene_error(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match="cannot read"):
        load_problem_scene(tmp_path / "nothing.pddl")
