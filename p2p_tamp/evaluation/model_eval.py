"""`p2p eval-model`: single-step and multi-step (horizon) accuracy of a relational dynamics model.

Single step, on held-out transitions: F1 per predicate and per group for the relations detected at
t (D_r(E(o_t))) and predicted for t+1 (D_r(z'_t+1)), the latter also split into the moved
object's relations (its unary predicates and every pair it belongs to) and the other objects', and
beside two references: the relations detected on the real t+1 clouds (D_r(E(o_t+1))) and
persistence (the labels at t taken as those at t+1, no model), and two bounds: the prediction with
only the moved object's relations replaced, by those detected on the t+1 clouds or by the exact
labels (what improving the moved object's prediction alone can reach); and the pose error
|δp − Δp| in cm, for the moved object also per primitive and beside a model-free reference: for
pick-and-place/-toss, the commanded displacement (target minus the moved cloud's centre) taken as
the prediction.
Multi step, on held-out trajectories: the hybrid and latent rollouts from o_1 along the recorded
actions; per horizon h = 1..H, the xy position error (cm) of the movable objects and the F1 of
the spatial + feasibility predicates decoded at step h (the paper's results figure, c–d).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor

from p2p_tamp.detect.state import crop_to_extents
from p2p_tamp.model.decoders import Relations
from p2p_tamp.model.extent import ExtentDecoder
from p2p_tamp.model.metrics import PredicateCounts, merge_counts, pair_mask, predicate_counts
from p2p_tamp.model.rd_model import RDModel, action_input, is_translation, target_offset
from p2p_tamp.rollout import ActionSequence, rollout
from p2p_tamp.training.batch import TransitionBatch
from p2p_tamp.vocabulary import (
    FEASIBILITY_PREDICATES,
    PRIMITIVES,
    SPATIAL_PREDICATES,
    UNARY_PREDICATES,
)

GROUPS = {
    "unary": UNARY_PREDICATES,
    "spatial": SPATIAL_PREDICATES,
    "feasibility": FEASIBILITY_PREDICATES,
}


def group_f1(counts: Mapping[str, PredicateCounts], names: Sequence[str]) -> float:
    """Micro-averaged F1 over the predicates `names`."""
    total = PredicateCounts()
    for name in names:
        total = total.add(counts.get(name, PredicateCounts()))
    return total.f1


def _f1_table(counts: Mapping[str, PredicateCounts]) -> dict[str, Any]:
    return {
        "per_predicate": {name: round(c.f1, 4) for name, c in counts.items()},
        "per_group": {g: round(group_f1(counts, names), 4) for g, names in GROUPS.items()},
    }


def crop_transitions(
    model: RDModel,
    decoder: ExtentDecoder,
    data: TransitionBatch,
    rng: np.random.Generator,
    batch_size: int = 64,
) -> TransitionBatch:
    """`data` with every movable object's cloud at t and t+1 (by its `movable` label) cut to the
    box `decoder` reads from it (or stretched to fill it), as the planner's ``--extents crop`` does
    (`detect.state.crop_to_extents`)."""
    movable = UNARY_PREDICATES.index("movable")
    cropped = {}
    for when in ("t", "t1"):
        points = getattr(data, f"points_{when}").numpy()
        use = (data.mask & (getattr(data, f"unary_{when}")[..., movable] > 0.5)).numpy()
        out = np.empty_like(points)
        for start in range(0, len(points), batch_size):
            rows = slice(start, start + batch_size)
            flat = points[rows].reshape(-1, *points.shape[2:])
            cut, _ = crop_to_extents(model, decoder, flat, use[rows].reshape(-1), rng)
            out[rows] = cut.reshape(points[rows].shape)
        cropped[f"points_{when}"] = torch.from_numpy(out)
    return replace(data, **cropped)


def evaluate_single_step(
    model: RDModel,
    data: TransitionBatch,
    batch_size: int = 64,
    thresholds: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """F1 tables ("current", "predicted", "detected_t1", "persistence", the last three also with
    "_moved_object" and "_other_objects" parts; "predicted_moved_as_detected_t1" and
    "predicted_moved_exact", the other objects' part of "predicted" with the moved object's part
    of "detected_t1" or exact) and pose-error statistics (cm)."""
    model.eval()
    current: dict[str, PredicateCounts] = {}
    # The t+1 prediction, the relations detected on the t+1 clouds, and the model-free reference
    # of keeping the relations at t, each over all relations and split into the moved object's and
    # the other objects': where the dynamics' errors are, and what it adds over persistence.
    split: dict[str, dict[str, PredicateCounts]] = {}
    errors: list[Tensor] = []
    moved_errors: list[Tensor] = []
    commanded_errors: list[Tensor] = []
    with torch.inference_mode():
        for start in range(0, len(data), batch_size):
            b = data.index(torch.arange(start, min(start + batch_size, len(data))))
            z = model.encode(b.points_t, b.mask)
            params = action_input(model, b.points_t, b.primitive, b.moved, b.params)
            out = model.step(z, b.mask, b.primitive, b.moved, b.surface, params)
            labels_t = (b.unary_t, b.spatial_t, b.feasibility_t)
            labels_t1 = (b.unary_t1, b.spatial_t1, b.feasibility_t1)
            current = merge_counts(
                current, predicate_counts(model.decode(z), *labels_t, b.mask, thresholds)
            )
            moved_slot = F.one_hot(b.moved, b.mask.shape[1]).bool() & b.mask
            for name, relations, used in (
                ("predicted", model.decode(out.z_next), thresholds),
                # What the decoder makes of the real t+1 clouds: the reference the prediction
                # would reach with a perfect latent dynamics.
                ("detected_t1", model.decode(model.encode(b.points_t1, b.mask)), thresholds),
                ("persistence", Relations(*labels_t), None),
            ):
                parts = _split_counts(relations, labels_t1, b.mask, moved_slot, used)
                for suffix, counts in parts.items():
                    split[name + suffix] = merge_counts(split.get(name + suffix, {}), counts)
            truth = (b.positions_t1 - b.positions_t)[..., :2]
            error = torch.linalg.vector_norm(out.dp - truth, dim=-1) * 100.0
            errors.append(error[b.mask])
            rows = torch.arange(len(b))
            moved_errors.append(error[rows, b.moved])
            translation = is_translation(b.primitive)
            commanded = target_offset(b.points_t, b.moved, b.params) - truth[rows, b.moved]
            commanded_errors.append(torch.linalg.vector_norm(commanded[translation], dim=-1) * 100)
    every, moved = torch.cat(errors).numpy(), torch.cat(moved_errors).numpy()
    primitive = data.primitive.numpy()
    # Bounds on what a better prediction of the moved object alone can reach: the other objects'
    # relations as predicted, the moved object's as the decoder detects them on the real t+1
    # clouds, or exact (every label at t+1 taken as predicted).
    others = split["predicted_other_objects"]
    exact = {
        name: PredicateCounts(tp=c.tp + c.fn)
        for name, c in split["persistence_moved_object"].items()
    }
    bounds = {
        "predicted_moved_as_detected_t1": merge_counts(others, split["detected_t1_moved_object"]),
        "predicted_moved_exact": merge_counts(others, exact),
    }
    return {
        "transitions": len(data),
        "current": _f1_table(current),
        **{name: _f1_table(counts) for name, counts in {**split, **bounds}.items()},
        # The manipulated object is the honest figure: most other objects do not move at all.
        "pose_error_cm": {
            "moved_object": _stats(moved),
            "all_objects": _stats(every),
            "moved_object_by_primitive": {
                name: _stats(moved[primitive == k])
                for k, name in enumerate(PRIMITIVES)
                if (primitive == k).any()
            },
            # No model: the translation's commanded displacement as the moved object's δp.
            "commanded_offset": _stats(torch.cat(commanded_errors).numpy()),
        },
    }


def _split_counts(
    relations: Relations,
    labels: tuple[Tensor, Tensor, Tensor],
    mask: Tensor,
    moved: Tensor,
    thresholds: Mapping[str, float] | None,
) -> dict[str, dict[str, PredicateCounts]]:
    """Counts keyed by report-name suffix: every relation (""), the moved object's relations (its
    unary predicates and every pair it is in) and the rest. moved: (K, M) bool, one per row."""
    pairs = pair_mask(mask)
    involved = (moved.unsqueeze(2) | moved.unsqueeze(1)) & pairs
    return {
        "": predicate_counts(relations, *labels, mask, thresholds),
        "_moved_object": predicate_counts(relations, *labels, moved, thresholds, pairs=involved),
        "_other_objects": predicate_counts(
            relations, *labels, mask & ~moved, thresholds, pairs=pairs & ~involved
        ),
    }


def _stats(values: np.ndarray) -> dict[str, float | None]:
    if values.size == 0:
        return {"count": 0, "median": None, "mean": None, "p90": None}
    return {
        "count": int(values.size),
        "median": round(float(np.median(values)), 3),
        "mean": round(float(values.mean()), 3),
        "p90": round(float(np.percentile(values, 90)), 3),
    }


def _relation_counts(
    rel: Relations, arrays: Mapping[str, Tensor], t: int, mask: Tensor
) -> dict[str, PredicateCounts]:
    return predicate_counts(
        rel, arrays["unary"][:, t], arrays["spatial"][:, t], arrays["feasibility"][:, t], mask
    )


def evaluate_horizons(
    model: RDModel,
    trajectories: Mapping[str, np.ndarray],
    strategies: Sequence[str] = ("hybrid", "latent"),
    batch_size: int = 32,
) -> dict[str, Any]:
    """Per strategy and horizon h = 1..H: median xy position error (cm) of movable objects and F1 of
    spatial + feasibility predicates at step h, from rollouts along the recorded actions."""
    model.eval()
    arrays = {
        k: torch.from_numpy(np.ascontiguousarray(v))
        for k, v in trajectories.items()
        if k != "names"
    }
    n, horizon = arrays["primitive"].shape
    report: dict[str, Any] = {"trajectories": n, "horizon": horizon}
    for strategy in strategies:
        errors: list[list[Tensor]] = [[] for _ in range(horizon + 1)]
        counts: list[dict[str, PredicateCounts]] = [{} for _ in range(horizon + 1)]
        with torch.inference_mode():
            for start in range(0, n, batch_size):
                part = {k: v[start : start + batch_size] for k, v in arrays.items()}
                mask = part["mask"]
                actions = ActionSequence(
                    part["primitive"], part["moved"], part["surface"], part["params"]
                )
                result = rollout(strategy, model, part["points"][:, 0], mask, actions)
                movable = mask & (part["unary"][:, 0, :, UNARY_PREDICATES.index("movable")] > 0.5)
                truth = part["positions"] - part["positions"][:, :1]
                for t in range(horizon + 1):
                    diff = result.displacements[:, t, :, :2] - truth[:, t, :, :2]
                    errors[t].append(torch.linalg.vector_norm(diff, dim=-1)[movable] * 100.0)
                    counts[t] = merge_counts(
                        counts[t], _relation_counts(result.relations[t], part, t, mask)
                    )
        per_h = []
        for t in range(1, horizon + 1):
            err = torch.cat(errors[t]).numpy()
            per_h.append(
                {
                    "h": t,
                    "position_error_cm_median": round(float(np.median(err)), 3),
                    "position_error_cm_mean": round(float(err.mean()), 3),
                    "f1_spatial_feasibility": round(
                        group_f1(counts[t], (*SPATIAL_PREDICATES, *FEASIBILITY_PREDICATES)), 4
                    ),
                    "f1_spatial": round(group_f1(counts[t], SPATIAL_PREDICATES), 4),
                    "f1_feasibility": round(group_f1(counts[t], FEASIBILITY_PREDICATES), 4),
                }
            )
        report[strategy] = per_h
    return report
