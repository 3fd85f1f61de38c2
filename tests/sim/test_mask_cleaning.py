"""Mask cleaning on rendered test scenes: noisy masks' clouds come back near the exact ones
(`evaluation.cleaning.extent_errors`, what `p2p bench cleaning` reports)."""

from pathlib import Path

import pytest

from p2p_tamp.bench import bench_cleaning
from p2p_tamp.evaluation.cleaning import extent_errors

ROOT = Path(__file__).resolve().parents[2] / "problems/test"
PROBLEMS = [ROOT / "packing/packing-4-0.pddl", ROOT / "retrieval/retrieval-4-1.pddl"]

pytestmark = [pytest.mark.sim]


def test_cleaning_brings_noisy_clouds_back_near_the_exact_ones() -> None:
    figures = extent_errors(PROBLEMS, (0, 5, 10))
    assert figures["objects_scored"] == 2 * 3 * 4  # two scenes, three draws, four objects
    for kernel in ("5", "10"):
        raw, cleaned = figures["kernels"][kernel]["as_given"], figures["kernels"][kernel]["cleaned"]
        assert cleaned["median_cm"] < 0.25 * raw["median_cm"]
        assert cleaned["median_cm"] < 1.0
        assert cleaned["p90_cm"] < 0.5 * raw["p90_cm"]
    # Exact masks are left almost as they are.
    assert figures["kernels"]["0"]["cleaned"]["median_cm"] < 0.5
    exact = figures["kernels"]["0"]["as_given"]["narrower_share_by_class"]
    assert set(exact) == {"mug", "cylinder", "cup"} and set(exact.values()) == {0.0}


def test_bench_cleaning_refuses_a_bad_count() -> None:
    with pytest.raises(ValueError, match="--problems"):
        bench_cleaning(0)
