import numpy as np
import pytest
import torch

from p2p_tamp.evaluation.model_eval import evaluate_single_step
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.metrics import pair_mask
from p2p_tamp.model.rd_model import RDModel, action_input
from p2p_tamp.training.batch import TransitionBatch
from p2p_tamp.training.synthetic import synthetic_arrays
from p2p_tamp.vocabulary import PRIMITIVES


def test_pose_error_per_primitive_and_the_commanded_displacement_reference() -> None:
    arrays = synthetic_arrays(16, 3, np.random.default_rng(0))
    rows = np.arange(16)
    cloud = arrays["points_t"][rows, arrays["moved"]]
    centre = (cloud.max(1) + cloud.min(1))[:, :2] / 2
    truth = (arrays["positions_t1"] - arrays["positions_t"])[rows, arrays["moved"], :2]
    # World-frame targets that miss the true displacement by exactly 3 cm in x.
    arrays["params"][:, :2] = centre + truth + np.array([0.03, 0.0], np.float32)
    arrays["primitive"][:6] = PRIMITIVES.index("open")
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), "delta")
    pose = evaluate_single_step(model, TransitionBatch.from_numpy(arrays))["pose_error_cm"]
    assert pose["commanded_offset"]["count"] == 10
    assert pose["commanded_offset"]["median"] == pytest.approx(3.0, abs=1e-3)
    by_primitive = pose["moved_object_by_primitive"]
    assert {k: v["count"] for k, v in by_primitive.items()} == {"pick_and_place": 10, "open": 6}
    assert pose["moved_object"]["count"] == 16


def test_persistence_reference_and_the_moved_object_split() -> None:
    """t+1 labels = t labels with every relation of the moved object negated: persistence is
    perfect on the other objects and gets none of the moved object's relations right."""
    arrays = synthetic_arrays(24, 4, np.random.default_rng(1))
    rows = np.arange(24)
    for key in ("unary", "spatial", "feasibility"):
        arrays[f"{key}_t1"] = arrays[f"{key}_t"].copy()
    moved = arrays["moved"]
    arrays["unary_t1"][rows, moved] = 1 - arrays["unary_t"][rows, moved]
    for key in ("spatial_t1", "feasibility_t1"):
        arrays[key][rows, moved] = 1 - arrays[key.replace("t1", "t")][rows, moved]
        arrays[key][rows, :, moved] = 1 - arrays[key.replace("t1", "t")][rows, :, moved]
    torch.manual_seed(0)
    report = evaluate_single_step(
        RDModel(ModelConfig.small(), "delta"), TransitionBatch.from_numpy(arrays)
    )
    other = report["persistence_other_objects"]["per_group"]
    assert other == {"unary": 1.0, "spatial": 1.0, "feasibility": 1.0}
    assert report["persistence_moved_object"]["per_group"] == {
        "unary": 0.0,
        "spatial": 0.0,
        "feasibility": 0.0,
    }
    assert 0.0 < report["persistence"]["per_group"]["spatial"] < 1.0
    for name in ("predicted", "detected_t1"):
        for part in ("", "_moved_object", "_other_objects"):
            assert set(report[name + part]["per_group"]) == {"unary", "spatial", "feasibility"}


def test_detection_on_the_t1_clouds_is_the_detection_at_t_when_nothing_moves() -> None:
    arrays = synthetic_arrays(12, 3, np.random.default_rng(2))
    for key in ("points", "unary", "spatial", "feasibility"):
        arrays[f"{key}_t1"] = arrays[f"{key}_t"].copy()
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), "delta")
    report = evaluate_single_step(model, TransitionBatch.from_numpy(arrays))
    assert report["detected_t1"] == report["current"]
    assert report["persistence"]["per_group"] == {"unary": 1.0, "spatial": 1.0, "feasibility": 1.0}


def test_bounds_replace_only_the_moved_objects_relations() -> None:
    """The bound tables equal the prediction with the moved object's pairs swapped, pair by pair,
    for the detection on the t+1 clouds or for the labels (computed here without the counts)."""
    arrays = synthetic_arrays(20, 4, np.random.default_rng(3))
    batch = TransitionBatch.from_numpy(arrays)
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), "delta").eval()
    report = evaluate_single_step(model, batch)
    with torch.inference_mode():
        z = model.encode(batch.points_t, batch.mask)
        params = action_input(model, batch.points_t, batch.primitive, batch.moved, batch.params)
        out = model.step(z, batch.mask, batch.primitive, batch.moved, batch.surface, params)
        predicted = model.decode(out.z_next).spatial > 0.5
        detected = model.decode(model.encode(batch.points_t1, batch.mask)).spatial > 0.5
    labels = batch.spatial_t1 > 0.5
    pairs = pair_mask(batch.mask)
    moved = torch.nn.functional.one_hot(batch.moved, 4).bool()
    involved = ((moved.unsqueeze(2) | moved.unsqueeze(1)) & pairs).unsqueeze(-1)
    valid = pairs.unsqueeze(-1).expand_as(labels)

    def f1(guess: torch.Tensor) -> float:
        tp = int((guess & labels & valid).sum())
        wrong = int((guess ^ labels)[valid].sum())
        return 2 * tp / (2 * tp + wrong)

    bounds = {
        "predicted_moved_as_detected_t1": torch.where(involved, detected, predicted),
        "predicted_moved_exact": torch.where(involved, labels, predicted),
    }
    for name, guess in bounds.items():
        assert report[name]["per_group"]["spatial"] == pytest.approx(f1(guess), abs=1e-4)
    assert report["predicted_moved_exact"]["per_group"]["spatial"] > f1(predicted)
