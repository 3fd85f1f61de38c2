"""Encoder throughput benchmark: `python -m p2p_tamp.model.bench [batch] [repeats]`."""

from __future__ import annotations

import json
import resource
import statistics
import sys
import time
from typing import Any

import torch

from p2p_tamp.allocator import keep_freed_memory
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.encoder import PointConvEncoder

#: ≈ 24 MFLOP per cloud at ≈ 88 GFLOP/s (fp32 matmul, 2 threads on the dev machine).
FLOOR_US_PER_CLOUD = 300.0


def bench_encoder(
    batch: int = 512,
    repeats: int = 10,
    warmup: int = 2,
    config: ModelConfig | None = None,
    seed: int = 0,
) -> dict[str, Any]:
    """Time PointConvEncoder forward (inference mode) on `batch` random clouds of 128 points.

    Returns µs per cloud (median and min over `repeats` timed runs), the ratio of the median to the
    0.3 ms/cloud arithmetic floor, the thread count used, the minor page faults per timed run
    (near 0 once the process keeps freed memory, see `p2p_tamp.allocator`), and `compiled`:
    whether the forward ran through torch.compile (it does not; the encoder has one eager torch
    code path, see `p2p_tamp.model.encoder`).
    """
    if batch < 1 or repeats < 1 or warmup < 0:
        raise ValueError(
            f"need batch ≥ 1, repeats ≥ 1, warmup ≥ 0; got {batch}, {repeats}, {warmup}"
        )
    generator = torch.Generator().manual_seed(seed)
    config = config or ModelConfig()
    torch.manual_seed(seed)
    encoder = PointConvEncoder(config).eval()
    # Object-sized clouds (≈ 10 cm) at table positions, as the planner feeds them.
    centres = torch.rand(batch, 1, 3, generator=generator) * 0.6 + 0.3
    points = centres + torch.rand(batch, config.points_per_object, 3, generator=generator) * 0.1
    times, faults = [], 0
    with torch.inference_mode():
        for i in range(warmup + repeats):
            before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            start = time.perf_counter()
            encoder(points)
            if i >= warmup:
                times.append(time.perf_counter() - start)
                faults += resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    per_cloud = [t / batch * 1e6 for t in times]
    median = statistics.median(per_cloud)
    return {
        "batch": batch,
        "repeats": repeats,
        "threads": torch.get_num_threads(),
        "us_per_cloud_median": median,
        "us_per_cloud_min": min(per_cloud),
        "ratio_to_floor": median / FLOOR_US_PER_CLOUD,
        "minor_page_faults_per_run": faults / repeats,
        "compiled": False,
    }


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    batch = int(args[0]) if args else 512
    repeats = int(args[1]) if len(args) > 1 else 10
    keep_freed_memory()  # as the p2p CLI does
    print(json.dumps(bench_encoder(batch, repeats), indent=2))


if __name__ == "__main__":
    main()
