"""The shipped kitchen domain (with its bindings), checkpoints and test catalogue, as package
data: found from wherever the package is installed, not from the working directory. In a source
checkout these are links to the repository's `domains/`, `learned_models/` and `problems/`; a
wheel holds copies."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path
from typing import Final

#: The package's own folder of shipped files (a real directory: the package is not zipped).
ROOT: Final = Path(str(files(__name__)))
#: The shipped checkpoints, one folder per variant (`delta`, `absolute`, `erd`, `pairwise`).
MODELS: Final = ROOT / "learned_models"
DOMAINS: Final = ROOT / "domains"
#: The benchmark's test catalogue, one folder per family (`packing/packing-4-0.pddl`, …).
TEST_PROBLEMS: Final = ROOT / "problems" / "test"
GOAL_PHRASINGS: Final = ROOT / "problems" / "goal_phrasings.json"


def models_name(model_dir: str | Path) -> str:
    """How reports name a checkpoint folder: the shipped one by the name the repository gives
    it, `learned_models` (reports name no machine's paths), any other as given."""
    return "learned_models" if Path(model_dir).resolve() == MODELS.resolve() else str(model_dir)


def shipped_domain(name: str) -> Path | None:
    """The shipped `<name>.pddl` (its bindings beside it), or None when none is shipped."""
    path = DOMAINS / f"{name}.pddl"
    return path if path.is_file() else None


def test_problems() -> Path:
    """The test catalogue: `problems/test` of the working directory when it has one (a checkout:
    reports keep naming it by that relative path), else the shipped copy."""
    here = Path("problems/test")
    return here if here.is_dir() else TEST_PROBLEMS
