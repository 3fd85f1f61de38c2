import dataclasses

import pytest
import torch

from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.decoders import Relations
from p2p_tamp.model.dynamics import build_dynamics, dynamics_variants
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.vocabulary import MAX_PARAMETERS, PRIMITIVES

VARIANTS = ("delta", "absolute", "erd", "pairwise")


def _model(variant: str, seed: int = 0) -> RDModel:
    torch.manual_seed(seed)
    return RDModel(ModelConfig.small(), variant).eval()


def _inputs(k: int, m: int, seed: int = 1) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return {
        "points": torch.rand(k, m, 128, 3, generator=g),
        "primitive": torch.randint(0, len(PRIMITIVES), (k,), generator=g),
        "moved": torch.zeros(k, dtype=torch.long),
        "surface": torch.ones(k, dtype=torch.long),
        "params": torch.rand(k, MAX_PARAMETERS, generator=g),
    }


def _run(model: RDModel, x: dict[str, torch.Tensor], mask: torch.Tensor, slots=None):
    with torch.inference_mode():
        z = model.encode(x["points"], mask, slots)
        out = model.step(z, mask, x["primitive"], x["moved"], x["surface"], x["params"], slots)
        return z, out, model.decode(out.z_next)


def test_registry_lists_variants_and_rejects_unknown() -> None:
    assert set(VARIANTS) <= set(dynamics_variants())
    with pytest.raises(ValueError, match=r"known: .*delta"):
        build_dynamics("nope", ModelConfig.small())


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("m", [2, 5])
def test_shapes(variant: str, m: int) -> None:
    model = _model(variant)
    x = _inputs(3, m)
    mask = torch.ones(3, m, dtype=torch.bool)
    z, out, rel = _run(model, x, mask)
    d = model.config.latent_dim
    assert z.shape == out.z_next.shape == out.dz.shape == (3, m, d)
    assert out.dp.shape == (3, m, 2)
    assert rel.unary.shape == (3, m, 3)
    assert rel.spatial.shape == (3, m, m, 9)
    assert rel.feasibility.shape == (3, m, m, 2)
    assert torch.allclose(out.z_next, z + out.dz, atol=1e-5)
    assert float(rel.spatial.min()) >= 0 and float(rel.spatial.max()) <= 1


@pytest.mark.parametrize("variant", VARIANTS)
def test_absent_objects_do_not_change_present_outputs(variant: str) -> None:
    model = _model(variant)
    x = _inputs(2, 5)
    mask = torch.tensor([[1, 1, 1, 0, 0], [1, 1, 0, 1, 0]], dtype=torch.bool)
    z_a, out_a, rel_a = _run(model, x, mask)
    garbage = dict(x)
    garbage["points"] = x["points"].clone()
    garbage["points"][~mask] = torch.randn(int((~mask).sum()), 128, 3) * 3
    z_b, out_b, _ = _run(model, garbage, mask)
    assert torch.allclose(z_a, z_b)
    assert torch.allclose(out_a.z_next[mask], out_b.z_next[mask], atol=1e-5)
    assert torch.allclose(out_a.dp[mask], out_b.dp[mask], atol=1e-6)
    assert (out_a.dp[~mask] == 0).all() and (z_a[~mask] == 0).all()
    # Also with the absent objects dropped entirely (M = 3 for the first scene).
    keep = torch.tensor([0, 1, 2])
    x3 = {k: (v[:1, keep] if k == "points" else v[:1]) for k, v in x.items()}
    _, out_c, rel_c = _run(model, x3, torch.ones(1, 3, dtype=torch.bool))
    assert torch.allclose(out_a.z_next[0, :3], out_c.z_next[0], atol=1e-5)
    assert torch.allclose(rel_a.spatial[0, :3, :3], rel_c.spatial[0], atol=1e-6)


@pytest.mark.parametrize("variant", VARIANTS)
def test_permuting_objects_with_their_slots_permutes_outputs(variant: str) -> None:
    model = _model(variant)
    x = _inputs(2, 4)
    mask = torch.ones(2, 4, dtype=torch.bool)
    slots = torch.tensor([[5, 0, 2, 7], [1, 3, 4, 6]])
    _, out, rel = _run(model, x, mask, slots)
    perm = torch.tensor([2, 0, 3, 1])
    inverse = perm.argsort()
    px = dict(x)
    px["points"] = x["points"][:, perm]
    px["moved"], px["surface"] = inverse[x["moved"]], inverse[x["surface"]]
    _, pout, prel = _run(model, px, mask, slots[:, perm])
    assert torch.allclose(pout.z_next, out.z_next[:, perm], atol=1e-5)
    assert torch.allclose(pout.dp, out.dp[:, perm], atol=1e-6)
    assert torch.allclose(prel.spatial, rel.spatial[:, perm][:, :, perm], atol=1e-6)
    assert torch.allclose(prel.unary, rel.unary[:, perm], atol=1e-6)


def _assert_rows_as_alone(model: RDModel, x: dict[str, torch.Tensor], mask: torch.Tensor):
    """Each row's dynamics output in the batch equals its output run alone; the batch's."""
    _, out, _ = _run(model, x, mask)
    for i in range(len(mask)):
        xi = {k: v[i : i + 1] for k, v in x.items()}
        _, oi, _ = _run(model, xi, mask[i : i + 1])
        assert torch.allclose(oi.z_next, out.z_next[i : i + 1], atol=1e-5)
    return out


@pytest.mark.parametrize("variant", VARIANTS)
def test_mixed_primitive_batch_equals_separate_calls(variant: str) -> None:
    model = _model(variant)
    x = _inputs(4, 3)
    x["primitive"] = torch.tensor([0, 2, 0, 3])
    x["surface"] = torch.tensor([1, -1, 2, -1])
    mask = torch.ones(4, 3, dtype=torch.bool)
    _assert_rows_as_alone(model, x, mask)


@pytest.mark.parametrize("variant", VARIANTS)
def test_one_state_for_every_candidate_equals_each_alone(variant: str) -> None:
    """K candidates from one state with different actions (a CEM population's first step, which
    the erd dynamics runs its object transformer on once): each row as if it ran alone."""
    model = _model(variant)
    x = _inputs(5, 3)
    x["points"] = x["points"][:1].expand(5, -1, -1, -1)
    x["primitive"] = torch.full((5,), PRIMITIVES.index("pick_and_place"))
    mask = torch.ones(5, 3, dtype=torch.bool)
    out = _assert_rows_as_alone(model, x, mask)
    assert not torch.allclose(out.z_next[0], out.z_next[1], atol=1e-4)  # the actions differ


def test_action_changes_prediction_and_delta_flags() -> None:
    assert _model("delta").predicts_delta
    assert not _model("absolute").predicts_delta
    model = _model("delta")
    x = _inputs(1, 3)
    mask = torch.ones(1, 3, dtype=torch.bool)
    _, a, _ = _run(model, x, mask)
    x["params"] = x["params"] + 1.0
    _, b, _ = _run(model, x, mask)
    assert not torch.allclose(a.dz, b.dz)


def test_bad_action_indices_are_rejected() -> None:
    model = _model("delta")
    x = _inputs(1, 3)
    x["moved"] = torch.tensor([3])
    with pytest.raises(ValueError, match="moved"):
        _run(model, x, torch.ones(1, 3, dtype=torch.bool))


def test_relations_get_by_name() -> None:
    k, m = 2, 3
    rel = Relations(
        unary=torch.rand(k, m, 3),
        spatial=torch.rand(k, m, m, 9),
        feasibility=torch.rand(k, m, m, 2),
    )
    assert torch.equal(rel.get("left", 0, 2), rel.spatial[:, 0, 2, 0])
    assert torch.equal(rel.get("inside", 1, 0), rel.spatial[:, 1, 0, 8])
    assert torch.equal(rel.get("blocking_inside", 2, 1), rel.feasibility[:, 2, 1, 1])
    assert torch.equal(rel.get("drawer_open", 1), rel.unary[:, 1, 2])
    with pytest.raises(ValueError, match="unknown predicate"):
        rel.get("on_top", 0, 1)
    with pytest.raises(ValueError, match="binary"):
        rel.get("left", 0)


def test_default_config_parameter_counts() -> None:
    counts = {v: RDModel(ModelConfig(), v).parameter_count() for v in VARIANTS}
    assert counts["delta"] == counts["absolute"]
    assert counts["erd"] > counts["delta"] > counts["pairwise"]
    # Four per-primitive transformers of 2 layers (d 256, ff 1024) dominate: 4·2·(4·256² + 2·256·1024)
    # weights ≈ 6.3 M, plus the 0.36 M encoder, action MLPs and decoders.
    assert 6_500_000 < counts["delta"] < 7_500_000
    assert sum(counts.values()) < 30_000_000  # int8 storage: < 30 MB for all four variants


def test_config_round_trip() -> None:
    for config in (ModelConfig(), ModelConfig.small()):
        assert ModelConfig.from_dict(config.to_dict()) == config
    with pytest.raises(ValueError, match="unknown ModelConfig keys: bogus"):
        ModelConfig.from_dict({**ModelConfig().to_dict(), "bogus": 1})


def test_action_input_makes_place_targets_relative_to_the_moved_cloud() -> None:
    from p2p_tamp.model.rd_model import action_input
    from p2p_tamp.vocabulary import PRIMITIVES

    model = RDModel(ModelConfig.small(), "delta")
    points = torch.zeros(2, 3, 128, 3)
    points[:, 1, :, 0] = torch.linspace(0.2, 0.4, 128)  # object 1 spans x 0.2..0.4: centre 0.3
    points[:, 1, :, 1] = -0.1
    primitive = torch.tensor([PRIMITIVES.index("pick_and_place"), PRIMITIVES.index("open")])
    params = torch.tensor([[0.5, 0.2], [0.15, 0.0]])
    out = action_input(model, points, primitive, torch.tensor([1, 1]), params)
    assert torch.allclose(out[0], torch.tensor([0.2, 0.3]))
    assert torch.equal(out[1], params[1]), "an opening distance is already relative"
    world = RDModel(dataclasses.replace(ModelConfig.small(), relative_actions=False), "delta")
    assert torch.equal(action_input(world, points, primitive, torch.tensor([1, 1]), params), params)


@pytest.mark.parametrize("pre_norm", [True, False])
def test_delta_dynamics_can_predict_no_change(pre_norm: bool) -> None:
    # With the transformers' output projections at zero, a pre-norm delta model predicts δz = 0
    # exactly (z' = z). A post-norm one still ends in LayerNorm, so every token's δz keeps a
    # fixed, non-zero norm: why pre-norm is the default.
    torch.manual_seed(0)
    model = RDModel(dataclasses.replace(ModelConfig.small(), pre_norm=pre_norm), "delta").eval()
    for name, parameter in model.dynamics.named_parameters():
        if "out_proj" in name or "linear2" in name:
            torch.nn.init.zeros_(parameter)
    x = _inputs(4, 3)
    z, out, _ = _run(model, x, torch.ones(4, 3, dtype=torch.bool))
    norms = out.dz.norm(dim=-1)
    if pre_norm:
        assert torch.equal(out.z_next, z) and float(norms.max()) == 0.0
    else:
        assert float(norms.min()) > 1.0
