"""Relations → facts on crafted arrays: each fact's definition, the thresholds, and the masks."""

from __future__ import annotations

import numpy as np
import pytest

from p2p_tamp.symbolic.facts import (
    FACT_RELATIONS,
    FactThresholds,
    RelationArrays,
    ScoredFact,
    facts_from_relations,
)
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.vocabulary import FEASIBILITY_PREDICATES, SPATIAL_PREDICATES, UNARY_PREDICATES

#: cup (movable), box (movable), shelf (fixed), drawer (fixed, a drawer).
NAMES = ("cup", "box", "shelf", "drawer")
MOVABLE = np.array([True, True, False, False])
DRAWERS = np.array([False, False, False, True])
#: What all-zero relations give: the drawer is not open.
CLOSED = {Fact("closed", ("drawer",)): 1.0}


def _arrays(**relations: dict[tuple[int, ...], float]) -> RelationArrays:
    """Zero relations except the given entries, e.g. above={(0, 2): 0.9}."""
    m = len(NAMES)
    unary = np.zeros((m, len(UNARY_PREDICATES)))
    spatial = np.zeros((m, m, len(SPATIAL_PREDICATES)))
    feasibility = np.zeros((m, m, len(FEASIBILITY_PREDICATES)))
    for name, entries in relations.items():
        for index, value in entries.items():
            if name in UNARY_PREDICATES:
                unary[(*index, UNARY_PREDICATES.index(name))] = value
            elif name in SPATIAL_PREDICATES:
                spatial[(*index, SPATIAL_PREDICATES.index(name))] = value
            else:
                feasibility[(*index, FEASIBILITY_PREDICATES.index(name))] = value
    return RelationArrays(NAMES, unary, spatial, feasibility)


def _facts(
    relations: RelationArrays, thresholds: FactThresholds | None = None
) -> dict[Fact, float]:
    scored = facts_from_relations(relations, thresholds or FactThresholds.exact(), MOVABLE, DRAWERS)
    return {s.fact: s.probability for s in scored}


def test_on_needs_above_and_contact_and_scores_their_product() -> None:
    facts = _facts(_arrays(above={(0, 2): 0.9, (1, 2): 0.9}, contact={(0, 2): 0.8, (1, 2): 0.2}))
    assert facts == {Fact("on", ("cup", "shelf")): pytest.approx(0.72)} | CLOSED


def test_inside_is_the_relation_itself() -> None:
    facts = _facts(_arrays(inside={(0, 3): 0.7}))
    assert facts == {Fact("inside", ("cup", "drawer")): pytest.approx(0.7)} | CLOSED


def test_blocking_is_either_relation_and_scores_their_union() -> None:
    facts = _facts(_arrays(blocking_behind={(0, 1): 0.6}, blocking_inside={(1, 0): 0.7}))
    assert (
        facts
        == {
            Fact("blocking", ("box", "cup")): pytest.approx(0.7),
            Fact("blocking", ("cup", "box")): pytest.approx(0.6),
        }
        | CLOSED
    )
    both = _facts(_arrays(blocking_behind={(0, 1): 0.6}, blocking_inside={(0, 1): 0.4}))
    assert both == {Fact("blocking", ("cup", "box")): pytest.approx(1 - 0.4 * 0.6)} | CLOSED


def test_closed_is_not_open_and_only_drawers_get_either() -> None:
    closed = _facts(_arrays(drawer_open={(3,): 0.2, (0,): 0.9}))
    assert closed == {Fact("closed", ("drawer",)): pytest.approx(0.8)}
    opened = _facts(_arrays(drawer_open={(3,): 0.9}))
    assert opened == {Fact("opened", ("drawer",)): pytest.approx(0.9)}


def test_masks_keep_fixed_parts_out_of_the_first_argument_and_out_of_blocking() -> None:
    relations = _arrays(
        above={(2, 0): 1.0, (0, 0): 1.0},
        contact={(2, 0): 1.0, (0, 0): 1.0},
        inside={(3, 0): 1.0, (1, 1): 1.0},
        blocking_behind={(0, 2): 1.0, (2, 0): 1.0, (1, 1): 1.0},
    )
    # Fixed first arguments, fixed second arguments of blocking, and the diagonal all drop out.
    assert _facts(relations) == CLOSED


def test_a_relation_holds_only_strictly_above_its_threshold() -> None:
    relations = _arrays(above={(0, 2): 0.6}, contact={(0, 2): 0.6})
    thresholds = FactThresholds(**{**dict.fromkeys(FACT_RELATIONS, 0.5), "contact": 0.6})
    assert Fact("on", ("cup", "shelf")) not in _facts(relations, thresholds)
    relaxed = FactThresholds(**{**dict.fromkeys(FACT_RELATIONS, 0.5), "contact": 0.59})
    assert Fact("on", ("cup", "shelf")) in _facts(relations, relaxed)


def test_ground_truth_booleans_give_certain_facts_in_sorted_order() -> None:
    base = _arrays(
        above={(0, 2): 1, (1, 2): 1},
        contact={(0, 2): 1, (1, 2): 1},
        blocking_behind={(0, 1): 1},
        drawer_open={(3,): 1},
    )
    relations = RelationArrays(NAMES, base.unary > 0.5, base.spatial > 0.5, base.feasibility > 0.5)
    scored = facts_from_relations(relations, FactThresholds.exact(), MOVABLE, DRAWERS)
    assert scored == tuple(sorted(scored))
    assert [s.fact for s in scored] == [
        Fact("blocking", ("cup", "box")),
        Fact("on", ("box", "shelf")),
        Fact("on", ("cup", "shelf")),
        Fact("opened", ("drawer",)),
    ]
    assert all(isinstance(s, ScoredFact) and s.probability == 1.0 for s in scored)


def test_thresholds_from_a_mapping_name_a_missing_or_bad_key() -> None:
    table = dict.fromkeys(FACT_RELATIONS, 0.5)
    assert FactThresholds.from_mapping(table) == FactThresholds.exact()
    missing = {k: v for k, v in table.items() if k != "blocking_inside"}
    with pytest.raises(ValueError, match="'blocking_inside'"):
        FactThresholds.from_mapping(missing, "model.pt thresholds")
    with pytest.raises(ValueError, match=r"model\.pt thresholds: 'contact'"):
        FactThresholds.from_mapping({**table, "contact": "high"}, "model.pt thresholds")
    with pytest.raises(ValueError, match="'above'"):
        FactThresholds.from_mapping({**table, "above": 1.0})
