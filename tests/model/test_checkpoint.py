import copy
import json
from pathlib import Path

import pytest
import torch

from p2p_tamp.model.checkpoint import (
    CONFIG_FILE,
    WEIGHTS_FILE,
    CheckpointError,
    encode_state,
    load_checkpoint,
    roundtrip,
    save_checkpoint,
)
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.rd_model import RDModel


def _outputs(model: RDModel) -> torch.Tensor:
    g = torch.Generator().manual_seed(3)
    points = torch.rand(2, 3, 128, 3, generator=g)
    mask = torch.tensor([[True, True, True], [True, True, False]])
    with torch.inference_mode():
        z = model.encode(points, mask)
        step = model.step(
            z,
            mask,
            torch.tensor([0, 2]),
            torch.tensor([0, 1]),
            torch.tensor([1, -1]),
            torch.rand(2, 2, generator=g),
        )
        rel = model.decode(step.z_next)
    return torch.cat([step.z_next.flatten(), step.dp.flatten(), rel.spatial.flatten()])


@pytest.mark.parametrize("storage", ["float32", "float16", "int8"])
@pytest.mark.parametrize("variant", ["delta", "pairwise"])
def test_save_load_round_trip_gives_identical_outputs(
    tmp_path: Path, storage: str, variant: str
) -> None:
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), variant).eval()
    save_checkpoint(model, tmp_path, thresholds={"left": 0.4}, storage=storage)
    loaded = load_checkpoint(tmp_path, variant=variant, expected_config=ModelConfig.small())
    assert loaded.config.thresholds == {"left": 0.4}
    expected = roundtrip(copy.deepcopy(model), storage)
    assert torch.equal(_outputs(loaded.model), _outputs(expected))
    if storage == "float32":
        assert torch.equal(_outputs(loaded.model), _outputs(model))
    else:  # the precision loss is small: relative error of all outputs together under 2 %
        error = torch.linalg.vector_norm(_outputs(loaded.model) - _outputs(model))
        assert float(error / torch.linalg.vector_norm(_outputs(model))) < 0.02


def test_wrong_variant_and_config_are_refused(tmp_path: Path) -> None:
    save_checkpoint(RDModel(ModelConfig.small(), "delta"), tmp_path)
    with pytest.raises(CheckpointError, match="holds variant 'delta', requested 'absolute'"):
        load_checkpoint(tmp_path, variant="absolute")
    with pytest.raises(CheckpointError, match="transformer_ff: 128 != 64"):
        load_checkpoint(
            tmp_path,
            expected_config=ModelConfig.small().__class__(
                **{**ModelConfig.small().__dict__, "transformer_ff": 128}
            ),
        )


def test_old_format_version_is_refused(tmp_path: Path) -> None:
    save_checkpoint(RDModel(ModelConfig.small(), "delta"), tmp_path)
    config = json.loads((tmp_path / CONFIG_FILE).read_text())
    config["format_version"] = 0
    (tmp_path / CONFIG_FILE).write_text(json.dumps(config))
    with pytest.raises(CheckpointError, match="format_version 0, this code reads"):
        load_checkpoint(tmp_path)


class _Payload:
    def __reduce__(self):  # would run on unpickling if the loader allowed objects
        return (print, ("unpickled!",))


def test_pickled_objects_are_refused(tmp_path: Path) -> None:
    model = RDModel(ModelConfig.small(), "delta")
    save_checkpoint(model, tmp_path)
    state = {k: v for k, v in torch.load(tmp_path / WEIGHTS_FILE, weights_only=True).items()}
    state["evil"] = _Payload()  # type: ignore[assignment]
    torch.save(state, tmp_path / WEIGHTS_FILE)
    with pytest.raises(CheckpointError, match="refusing to unpickle"):
        load_checkpoint(tmp_path)


def test_mismatched_tensors_are_refused(tmp_path: Path) -> None:
    save_checkpoint(RDModel(ModelConfig.small(), "delta"), tmp_path)
    state = torch.load(tmp_path / WEIGHTS_FILE, weights_only=True)
    del state["pose_decoder.net.0.bias"]
    torch.save(state, tmp_path / WEIGHTS_FILE)
    with pytest.raises(CheckpointError, match=r"missing tensor 'pose_decoder\.net\.0\.bias'"):
        load_checkpoint(tmp_path)


def test_four_default_variants_fit_in_40_mb() -> None:
    total = 0
    for variant in ("delta", "absolute", "erd", "pairwise"):
        state = encode_state(RDModel(ModelConfig(), variant).state_dict(), "int8")
        total += sum(t.numel() * t.element_size() for t in state.values())
    assert total < 40_000_000
