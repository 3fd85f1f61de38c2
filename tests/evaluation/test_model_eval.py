import numpy as np
import pytest
import torch

from p2p_tamp.evaluation.model_eval import evaluate_single_step
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.rd_model import RDModel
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
