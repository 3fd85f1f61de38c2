"""Platt scaling of the goal score: how it maps probabilities, how it is read from a checkpoint,
that a fit never makes the held-out likelihood worse, and that the optimiser scores with it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.decoders import Relations
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.model.scaling import SCALING_KEY, ScoreScaling
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.training.batch import TransitionBatch
from p2p_tamp.training.calibration import calibrate_scaling
from p2p_tamp.training.synthetic import synthetic_arrays
from p2p_tamp.vocabulary import SPATIAL_PREDICATES
from tests.optimise.test_constraints import blank_relations, place, problem_for, run, set_relation


def test_scaling_maps_each_predicate_by_its_own_coefficients() -> None:
    scaling = ScoreScaling({"contact": (2.0, 0.0), "above": (1.0, 1.0)})
    p = torch.full((1, 2, 2, len(SPATIAL_PREDICATES)), 0.75)
    out = scaling.apply(Relations(torch.full((1, 2, 3), 0.6), p, torch.full((1, 2, 2, 2), 0.3)))
    logit = float(torch.logit(torch.tensor(0.75)))
    contact = SPATIAL_PREDICATES.index("contact")
    above = SPATIAL_PREDICATES.index("above")
    assert float(out.spatial[0, 0, 1, contact]) == pytest.approx(0.9, abs=1e-4)  # σ(2·logit)
    assert float(out.spatial[0, 0, 1, above]) == pytest.approx(
        float(torch.sigmoid(torch.tensor(logit + 1)))
    )
    assert torch.allclose(out.unary, torch.full((1, 2, 3), 0.6))  # not named: unchanged
    assert torch.allclose(out.feasibility, torch.full((1, 2, 2, 2), 0.3))


def test_scaling_is_read_from_a_checkpoints_extra_or_refused() -> None:
    assert ScoreScaling.from_extra({}, "config.json") is None
    read = ScoreScaling.from_extra({SCALING_KEY: {"contact": [1.5, -0.2]}}, "config.json")
    assert read == ScoreScaling({"contact": (1.5, -0.2)})
    with pytest.raises(ValueError, match=r"config\.json: score_scaling"):
        ScoreScaling.from_extra({SCALING_KEY: {"touching": [1.0, 0.0]}}, "config.json")


def test_a_fit_never_lowers_the_likelihood_it_was_fitted_on() -> None:
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), "delta").eval()
    batch = TransitionBatch.from_numpy(synthetic_arrays(24, 4, np.random.default_rng(0)))
    fitted = calibrate_scaling(model, [batch])
    assert fitted  # the synthetic labels hold both classes of most predicates
    scaling = ScoreScaling(fitted)
    with torch.inference_mode():
        raw = model.decode(model.encode(batch.points_t, batch.mask))
    scaled = scaling.apply(raw)
    i = SPATIAL_PREDICATES.index("contact")
    pairs = batch.mask[:, :, None] & batch.mask[:, None, :] & ~torch.eye(4, dtype=torch.bool)
    y = batch.spatial_t[..., i][pairs]

    def nll(r: Relations) -> float:
        return float(torch.nn.functional.binary_cross_entropy(r.spatial[..., i][pairs], y))

    assert nll(scaled) <= nll(raw) + 1e-6


def test_the_optimiser_scores_the_goal_with_the_checkpoints_scaling() -> None:
    relations = blank_relations()
    set_relation(relations, "above", "box_1", "shelf", 0.9)
    set_relation(relations, "contact", "box_1", "shelf", 0.8)
    goal = [Fact("on", ("box_1", "shelf"))]
    model, problem = problem_for([place("box_1", "shelf")], relations, goal)
    raw = run(model, problem, [[(-0.2, 0.15)]]).score
    scaled_problem = replace(problem, scaling=ScoreScaling({"contact": (2.0, 0.0)}))
    scaled = run(model, scaled_problem, [[(-0.2, 0.15)]]).score
    assert float(raw[0]) == pytest.approx(0.72, rel=1e-5)
    assert float(scaled[0]) == pytest.approx(0.9 * 16 / 17, rel=1e-4)  # σ(2·logit 0.8) = 16/17
