"""Detected facts: the scene's clouds are encoded once, the relation decoder's probabilities are
turned into the domain's facts with the checkpoint's calibrated thresholds (`symbolic.facts`).

The encoded features are kept, so the optimiser broadcasts them to its whole population instead
of encoding the same first observation again.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.symbolic.facts import (
    FACT_DEFINITIONS,
    FactThresholds,
    RelationArrays,
    ScoredFact,
    facts_from_relations,
)
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.translate import SceneTensors


@dataclass(frozen=True, eq=False)
class Detection:
    """What the model reads from one observation.

    scene: the clouds as the model takes them (K = 1); features (1, M, F) PointConv features of
    the present clouds (zero where absent); relations: decoded probabilities (M, ...); facts: those
    above threshold, with probabilities, over present objects only; boxes: (M, 2, 3) lower and
    upper corners, world frame, that an extent decoder read from the clouds as observed, before
    they were cut to them (`detect.state.crop_to_extents`; the cloud's own box where it read
    none), or None.
    """

    scene: SceneTensors
    features: Tensor
    relations: RelationArrays
    facts: tuple[ScoredFact, ...]
    seconds: float
    boxes: Tensor | None = None

    @property
    def names(self) -> tuple[str, ...]:
        return self.scene.names


def detect(
    model: RDModel,
    thresholds: FactThresholds,
    scene: SceneTensors,
    movable: np.ndarray,
    drawers: np.ndarray,
) -> Detection:
    """Encode `scene` once and decode its facts.

    movable, drawers: (M,) bool, from the problem's object types (names, not geometry).
    """
    start = time.perf_counter()
    with torch.no_grad():
        features = model.encode_features(scene.points, scene.mask)
        relations = model.decode(model.attach_slots(features, scene.mask, scene.slots))
    arrays = RelationArrays(
        scene.names,
        relations.unary[0].numpy(),
        relations.spatial[0].numpy(),
        relations.feasibility[0].numpy(),
    )
    present = scene.mask[0].numpy()
    facts = exclusive_support(
        facts_from_relations(arrays, thresholds, movable & present, drawers & present)
    )
    return Detection(scene, features, arrays, facts, time.perf_counter() - start)


def exclusive_support(facts: tuple[ScoredFact, ...]) -> tuple[ScoredFact, ...]:
    """An object rests on or in one thing: of its detected on/inside facts keep the most
    probable (an object inside the drawer is not also on the table the drawer stands over)."""
    best: dict[str, ScoredFact] = {}
    for scored in facts:
        fact = scored.fact
        if fact.predicate in ("on", "inside"):
            held = best.get(fact.args[0])
            if held is None or scored.probability > held.probability:
                best[fact.args[0]] = scored
    kept = set(best.values())
    return tuple(f for f in facts if f.fact.predicate not in ("on", "inside") or f in kept)


@dataclass(frozen=True)
class FactDiff:
    """Detected against true facts, over the predicates relations define (on, inside, …)."""

    matched: tuple[Fact, ...]
    missing: tuple[Fact, ...]  # true, not detected
    spurious: tuple[Fact, ...]  # detected, not true

    @property
    def precision(self) -> float:
        found = len(self.matched) + len(self.spurious)
        return len(self.matched) / found if found else 1.0

    @property
    def recall(self) -> float:
        true = len(self.matched) + len(self.missing)
        return len(self.matched) / true if true else 1.0


def compare_facts(detected: Iterable[Fact], truth: Iterable[Fact]) -> FactDiff:
    """Missing and spurious facts; facts of other predicates (hand-empty, container) are ignored."""
    ours = {f for f in detected if f.predicate in FACT_DEFINITIONS}
    true = {f for f in truth if f.predicate in FACT_DEFINITIONS}
    return FactDiff(
        tuple(sorted(ours & true)), tuple(sorted(true - ours)), tuple(sorted(ours - true))
    )
