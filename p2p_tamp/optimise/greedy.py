"""The greedy baseline (paper: "selects actions to avoid collisions without dynamics prediction
and long-horizon planning"): step by step, the first of K uniform samples whose placement is
collision-free and on its surface, given the observed clouds and the placements chosen so far.
The object is assumed to go exactly where it is commanded (the `commanded` rollout); no goal
score, no look-ahead."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import torch

from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.optimise.cem import OptimiseResult, OptimiseStatus
from p2p_tamp.optimise.evaluate import CONSTRAINTS, evaluate
from p2p_tamp.optimise.problem import OptimisationProblem
from p2p_tamp.vocabulary import MAX_PARAMETERS

_GEOMETRIC = ("collision", "off-surface")


def greedy(
    model: RDModel, problem: OptimisationProblem, samples: int, generator: torch.Generator
) -> OptimiseResult:
    start = time.perf_counter()
    h = problem.horizon
    chosen = torch.zeros(h, MAX_PARAMETERS)
    rejections = {c: [0] * h for c in CONSTRAINTS}
    found = True
    for t, step in enumerate(problem.steps):
        low, high = torch.as_tensor(step.low), torch.as_tensor(step.high)
        params = chosen[: t + 1].expand(samples, t + 1, MAX_PARAMETERS).clone()
        draw = low + (high - low) * torch.rand(samples, MAX_PARAMETERS, generator=generator)
        draw[:, step.dims :] = 0.0
        params[:, t] = draw
        partial = replace(problem, steps=problem.steps[: t + 1])
        result = evaluate(model, "commanded", partial, params)
        ok = torch.ones(samples, dtype=torch.bool)
        for name in _GEOMETRIC:
            rejections[name][t] = int(result.violations[name][:, t].sum())
            ok &= ~result.violations[name][:, t]
        hits = torch.nonzero(ok).flatten()
        row = int(hits[0]) if len(hits) else 0
        found &= bool(len(hits))
        chosen[t] = params[row, t]
    status = OptimiseStatus.SOLVED if found else OptimiseStatus.INFEASIBLE
    return OptimiseResult(
        status,
        chosen.numpy().astype(np.float32),
        1.0 if found else 0.0,
        found,
        (),
        {c: tuple(v) for c, v in rejections.items()},
        samples * h,
        (),
        (),
        time.perf_counter() - start,
    )
