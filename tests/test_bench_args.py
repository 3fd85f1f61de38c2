"""`p2p bench` arguments: bad counts are a ValueError naming the flag, before any work starts."""

from __future__ import annotations

import pytest

from p2p_tamp.bench import bench_datagen, bench_encoder, bench_stopping, bench_symbolic
from p2p_tamp.model.bench import bench_encoder as run_encoder


@pytest.mark.parametrize(
    ("kwargs", "flag"),
    [
        ({"workers": 0}, "--workers"),
        ({"workers": -3}, "--workers"),
        ({"transitions": 0}, "--transitions"),
        ({"transitions": -1}, "--transitions"),
    ],
)
def test_datagen_refuses_bad_counts(kwargs: dict[str, int], flag: str) -> None:
    with pytest.raises(ValueError, match=flag):
        bench_datagen(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "flag"),
    [
        ({"batch": 0}, "--batch"),
        ({"batch": -3}, "--batch"),
        ({"repeats": 0}, "--repeats"),
        ({"repeats": -2}, "--repeats"),
    ],
)
def test_encoder_refuses_bad_counts(kwargs: dict[str, int], flag: str) -> None:
    with pytest.raises(ValueError, match=flag):
        bench_encoder(**kwargs)


@pytest.mark.parametrize("kwargs", [{"batch": 0}, {"repeats": 0}, {"warmup": -1}])
def test_encoder_benchmark_function_refuses_bad_counts(kwargs: dict[str, int]) -> None:
    with pytest.raises(ValueError, match="batch ≥ 1, repeats ≥ 1, warmup ≥ 0"):
        run_encoder(**kwargs)


@pytest.mark.parametrize("problems", [0, -1])
def test_symbolic_refuses_bad_counts(problems: int) -> None:
    with pytest.raises(ValueError, match="--problems"):
        bench_symbolic(problems)


@pytest.mark.parametrize("problems", [0, -1])
def test_stopping_refuses_bad_counts(problems: int) -> None:
    with pytest.raises(ValueError, match="--problems"):
        bench_stopping(problems)
