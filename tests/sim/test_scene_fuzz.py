"""Fuzzed scene files: every mutation of a shipped scene either loads or raises SceneError.

Mutations replace values by NaN, infinities, huge or tiny numbers and values of the wrong type,
scale numbers, delete or duplicate entries and truncate the text. They run in this process: a
value that reached python-fcl or PyBullet unchecked could crash the interpreter, so the test
passing also says that none did.
"""

from __future__ import annotations

import copy
import json
import math
import random
from typing import Any

from p2p_tamp.sim.scene import Scene, SceneError
from tests.conftest import PROBLEMS

SEED = 20261216
MUTATIONS = 400
# A cabinet with an open drawer and a bin; a cupboard, a bin and every object class; two more.
SOURCES = [
    PROBLEMS / "test" / "drawer" / "drawer-4-11.scene.json",
    PROBLEMS / "test" / "multi-retrieval" / "multi-retrieval-6-13.scene.json",
    PROBLEMS / "test" / "packing" / "packing-4-0.scene.json",
    PROBLEMS / "train" / "retrieval" / "retrieval-2-0.scene.json",
]
BAD_VALUES: list[Any] = [
    math.nan,
    math.inf,
    -math.inf,
    1e300,
    -1e300,
    10**400,  # beyond float range
    1e9,
    -1e9,
    1e-300,
    0,
    -1,
    0.5,
    True,
    None,
    "",
    "x",
    "0.1",
    "random_urdfs/000/000.obj",
    [],
    {},
    [1, 2],
    [0.1] * 5,
    [math.nan] * 3,
    [1e300] * 3,
    [[0.1]],
    {"a": 1},
]


def _paths(node: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every node's path below the root (keys and indices)."""
    out = [path] if path else []
    if isinstance(node, dict):
        for key, value in node.items():
            out += _paths(value, (*path, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out += _paths(value, (*path, i))
    return out


def _parent(data: Any, path: tuple[Any, ...]) -> Any:
    for step in path[:-1]:
        data = data[step]
    return data


def _mutate_once(data: Any, rng: random.Random) -> str:
    path = rng.choice(_paths(data))
    parent, key = _parent(data, path), path[-1]
    kind = rng.random()
    if kind < 0.2:
        del parent[key]
        return f"delete {path}"
    if kind < 0.3 and isinstance(parent, list):
        parent.insert(key, copy.deepcopy(parent[key]))
        return f"duplicate {path}"
    value = parent[key]
    if kind < 0.45 and isinstance(value, int | float) and not isinstance(value, bool):
        factor = rng.choice([1e6, -1.0, 1e-6, 0.0, 1.5, 100.0])
        parent[key] = value * factor
        return f"scale {path} by {factor}"
    parent[key] = copy.deepcopy(rng.choice(BAD_VALUES))
    return f"set {path} = {parent[key]!r:.40}"


def mutate(text: str, rng: random.Random) -> tuple[str, str]:
    """A mutated copy of the scene ``text`` and what was done to it."""
    if rng.random() < 0.1:
        cut = rng.randrange(len(text))
        return text[:cut], f"truncate at {cut}"
    data = json.loads(text)
    done = [_mutate_once(data, rng) for _ in range(rng.choice([1, 1, 1, 2, 3]))]
    return json.dumps(data), "; ".join(done)


def test_mutated_scenes_load_or_raise_scene_error() -> None:
    rng = random.Random(SEED)
    texts = [p.read_text() for p in SOURCES]
    loaded, refused, wrong = 0, 0, []
    for i in range(MUTATIONS):
        source = f"mutant-{i}.scene.json"
        text, what = mutate(rng.choice(texts), rng)
        try:
            Scene.from_json(text, source)
        except SceneError as error:
            message = str(error)
            if not message.startswith(f"{source}: ") or "\n" in message:
                wrong.append(f"{what}: message not one line naming the file: {message!r}")
            refused += 1
        except Exception as error:  # anything else is the bug this test is for
            wrong.append(f"{what}: {type(error).__name__}: {error}")
        else:
            loaded += 1
    assert not wrong, "\n".join(wrong)
    # The mutations exercise both outcomes (a few change nothing that matters, e.g. a colour).
    assert loaded > 10 and refused > MUTATIONS // 2, (loaded, refused)
