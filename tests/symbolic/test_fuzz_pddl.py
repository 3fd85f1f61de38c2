"""Fuzzed problem files: every mutation of a shipped problem either loads or raises PddlError.

Mutations delete, replace or duplicate tokens and lines, truncate the text, and add bytes that are
not UTF-8. A parse costs ~0.3 s, so the run is small; the seed makes it the same every time.
"""

from __future__ import annotations

import random
from pathlib import Path

from p2p_tamp.symbolic.pddl import PddlError, load_task
from tests.conftest import KITCHEN, PROBLEMS

SEED = 20261216
MUTATIONS = 30
SOURCE = PROBLEMS / "test" / "drawer" / "drawer-2-0.pddl"
WORDS = [
    "(",
    ")",
    "()",
    "-",
    "?x",
    ":init",
    ":goal",
    ":objects",
    "(and",
    "(not",
    "(forall",
    "movable",
    "object",
    "robot",
    "kitchen",
    "blocks",
    "1e400",
    "nan",
    "=",
    "é",
    "",
    "on",
    "holding",
    "hand-empty",
    "shelf_low",
    "drawer_1",
]


def _misspelt(word: str, rng: random.Random) -> str:
    if len(word) < 2:
        return word + "x"
    i = rng.randrange(len(word) - 1)
    return word[:i] + word[i + 1] + word[i] + word[i + 2 :]  # two letters swapped


def mutate(text: str, rng: random.Random) -> tuple[bytes, str]:
    """A mutated copy of the problem ``text`` (as bytes) and what was done to it."""
    kind = rng.random()
    if kind < 0.1:
        cut = rng.randrange(len(text))
        return text[:cut].encode(), f"truncate at {cut}"
    if kind < 0.15:
        cut = rng.randrange(len(text))
        return text[:cut].encode() + b"\xff\xfe" + text[cut:].encode(), f"bad bytes at {cut}"
    lines = text.splitlines()
    if kind < 0.3:
        i = rng.randrange(len(lines))
        if rng.random() < 0.5:
            del lines[i]
            return "\n".join(lines).encode(), f"delete line {i + 1}"
        lines.insert(i, lines[i])
        return "\n".join(lines).encode(), f"duplicate line {i + 1}"
    # Tokens line by line, so that the header's comments stay comments.
    rows = [line.replace("(", " ( ").replace(")", " ) ").split() for line in lines]
    spots = [(r, c) for r, row in enumerate(rows) if row[:1] != [";"] for c in range(len(row))]
    done = []
    for _ in range(rng.choice([1, 1, 2, 3])):
        r, c = rng.choice(spots)
        row, choice = rows[r], rng.random()
        if c >= len(row):
            continue  # a token deleted before
        if choice < 0.3:
            done.append(f"line {r + 1}: delete {row[c]!r}")
            del row[c]
        elif choice < 0.6:
            done.append(f"line {r + 1}: misspell {row[c]!r}")
            row[c] = _misspelt(row[c], rng)
        else:
            row[c] = rng.choice(WORDS)
            done.append(f"line {r + 1}: token {c} = {row[c]!r}")
    return "\n".join(" ".join(row) for row in rows).encode(), "; ".join(done)


def test_mutated_problems_load_or_raise_pddl_error(tmp_path: Path) -> None:
    rng = random.Random(SEED)
    text = SOURCE.read_text()
    loaded, refused, wrong = 0, 0, []
    for i in range(MUTATIONS):
        data, what = mutate(text, rng)
        path = tmp_path / f"mutant-{i}.pddl"
        path.write_bytes(data)
        try:
            load_task(KITCHEN, path)
        except PddlError as error:
            message = str(error)
            if error.path != path or not message.startswith(f"{path}") or "\n" in message:
                wrong.append(f"{what}: message not one line naming the file: {message!r}")
            refused += 1
        except Exception as error:  # anything else is the bug this test is for
            wrong.append(f"{what}: {type(error).__name__}: {error}")
        else:
            loaded += 1
    assert not wrong, "\n".join(wrong)
    assert loaded > 0 and refused > MUTATIONS // 2, (loaded, refused)
