"""generate → train → eval-model through the `p2p` command, on a tiny run (small model).

Commands run in turn through one driver process (`tests.cli_driver.p2p_many`), a fork each, so
torch is imported once per test rather than once per command."""

import json
from pathlib import Path

import pytest

from tests.cli_driver import PIPELINE, Run, p2p_many

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def _run(folder: Path, *commands: list[str]) -> list[Run]:
    return p2p_many(commands, folder, PIPELINE)


def test_generate_train_eval(tmp_path: Path) -> None:
    data, traj, model = tmp_path / "data", tmp_path / "traj", tmp_path / "model"
    tuned, frozen = tmp_path / "tuned", tmp_path / "frozen"
    probes = tmp_path / "probes"
    made, traj_made, trained, again, evaluated, tune, tuned_eval, freeze, frozen_eval, alone, other, extent, no_boxes, cropped, no_crop, probed, penetration, no_probes = _run(
        tmp_path / "runs",
        ["generate", "--transitions", "16", "--shard-size", "8", "--seed", "4", "--out", str(data), "--json"],
        ["generate", "--transitions", "4", "--horizon", "2", "--seed", "5", "--out", str(traj), "--json"],
        ["train", "--data", str(data), "--small", "--epochs", "1", "--dropout", "0.25", "--out", str(model), "--json"],
        ["train", "--data", str(data), "--small", "--epochs", "1", "--out", str(model)],
        ["eval-model", "--model", str(model), "--data", str(data), "--data", str(traj), "--card", "--json"],
        # Fine-tuning from that checkpoint: its card tells both runs apart.
        ["train", "--data", str(data), "--init", str(model), "--epochs", "1", "--out", str(tuned)],
        ["eval-model", "--model", str(tuned), "--data", str(data), "--card", "--json"],
        # Stage two: all but the encoder, on its cached features, the moved relations weighted.
        ["train", "--data", str(data), "--init", str(tuned), "--freeze-encoder", "--moved-weight", "4", "--epochs", "1", "--out", str(frozen)],
        ["eval-model", "--model", str(frozen), "--data", str(data), "--card"],
        ["train", "--data", str(data), "--freeze-encoder", "--out", str(tmp_path / "x")],
        ["train", "--data", str(data), "--init", str(model), "--variant", "erd", "--out", str(tmp_path / "erd")],
        # The extent decoder, trained on the frozen encoder, stored beside the checkpoint.
        ["train-extent", "--model", str(model), "--data", str(data), "--val", str(data), "--epochs", "2", "--json"],
        ["train-extent", "--model", str(model), "--data", str(traj)],
        # The clouds cut to that decoder's boxes first, as p2p plan --extents crop does.
        ["eval-model", "--model", str(model), "--data", str(data), "--crop", "--json"],
        ["eval-model", "--model", str(model), "--data", str(traj), "--crop"],
        # The interpenetration decoder, on placement probes rolled out by the frozen model.
        ["generate", "--task", "packing", "--transitions", "24", "--probes", "6", "--seed", "6", "--out", str(probes), "--json"],
        ["train-interpenetration", "--model", str(model), "--data", str(probes), "--val", str(probes), "--epochs", "2", "--json"],
        ["train-interpenetration", "--model", str(model), "--data", str(data)],
    )  # fmt: skip
    assert made.returncode == 0, made.stderr
    assert json.loads(made.stdout)["written"] == 16
    assert traj_made.returncode == 0, traj_made.stderr
    assert trained.returncode == 0, trained.stderr
    assert json.loads(trained.stdout)["epochs"] == 1
    stored = json.loads((model / "config.json").read_text())
    assert stored["model"]["dropout"] == 0.25
    assert (model / "weights.pt").exists() and (model / "config.json").exists()
    assert again.returncode == 2 and "--resume" in again.stderr

    assert evaluated.returncode == 0, evaluated.stderr
    report = json.loads(evaluated.stdout)
    single = report["single_step"][str(data)]
    assert set(single["current"]["per_group"]) == {"unary", "spatial", "feasibility"}
    horizons = report["multi_step"][str(traj)]
    assert [h["h"] for h in horizons["hybrid"]] == [1, 2]
    assert [h["h"] for h in horizons["latent"]] == [1, 2]
    card = (model / "MODEL_CARD.md").read_text()
    assert f"`{data.name}`: 16 transitions" in card and "--shard-size 8" in card
    assert "| 2 |" in card and "## Targets" in card
    # Targets are judged on the one-step prediction D_r(z'_{t+1}), and show the measured value.
    predicted_spatial = single["predicted"]["per_group"]["spatial"]
    verdict = "met" if predicted_spatial >= 0.95 else "**missed**"
    assert (
        f"- single-step spatial F1 (predicted for t+1) ≥ 0.95: {verdict} ({predicted_spatial:.3f})"
        in card
    )
    assert json.loads((model / "eval.json").read_text()) == report

    assert tune.returncode == 0, tune.stderr
    assert tuned_eval.returncode == 0, tuned_eval.stderr
    card = (tuned / "MODEL_CARD.md").read_text()
    assert (
        f"Run 1 (its weights were then in `{model.name}`):" in card
        and "Run 2, this checkpoint:" in card
    )
    assert card.count(f"`{data.name}`: 16 transitions") >= 2
    assert "- trained in ≤ 90 min wall time, all runs: met" in card

    assert freeze.returncode == 0, freeze.stderr
    assert frozen_eval.returncode == 0, frozen_eval.stderr
    card = (frozen / "MODEL_CARD.md").read_text()
    assert card.count("its weights were then in") == 2 and "Run 3, this checkpoint:" in card
    assert "Training wall time over all 3 runs:" in card
    assert "encoder frozen (`--freeze-encoder`)" in card
    assert "weigh 4× the others' in L_fp (`--moved-weight 4`)" in card
    assert "encoding the clouds took" in card
    assert alone.returncode == 2 and "give it with --init" in alone.stderr
    assert other.returncode == 2 and "holds variant 'delta', requested 'erd'" in other.stderr

    assert extent.returncode == 0, extent.stderr
    figures = json.loads(extent.stdout)
    assert len(figures["loss"]) == 2 and figures["samples"] > 16
    assert set(figures["median_corner_error_cm"]) == {str(data)}
    assert (model / "extent.pt").exists() and (model / "extent.json").exists()
    assert (
        no_boxes.returncode == 2 and "single-step transitions with exact boxes" in no_boxes.stderr
    )

    assert cropped.returncode == 0, cropped.stderr
    report = json.loads(cropped.stdout)
    assert report["crop"] is True and str(data) in report["single_step"]
    assert no_crop.returncode == 2 and "--crop takes single-step transitions" in no_crop.stderr

    assert probed.returncode == 0, probed.stderr
    assert json.loads(probed.stdout)["kind"] == "placements"
    assert penetration.returncode == 0, penetration.stderr
    figures = json.loads(penetration.stdout)
    assert figures["probes"] == 24 and len(figures["loss"]) == 2
    assert 0.05 <= figures["threshold"] <= 0.95
    assert set(figures["held_out"][str(probes)]) == {"pairs", "positives", "decoder", "cloud_boxes"}
    stored = json.loads((model / "interpenetration.json").read_text())
    assert stored["threshold"] == figures["threshold"] and (model / "interpenetration.pt").exists()
    assert no_probes.returncode == 2 and "learns from placement probes" in no_probes.stderr


def test_bad_dropout_is_named_before_data_is_read(tmp_path: Path) -> None:
    (out,) = _run(
        tmp_path / "runs",
        ["train", "--data", str(tmp_path / "none"), "--dropout", "1", "--out", str(tmp_path)],
    )
    assert out.returncode == 2
    assert "dropout: must be in [0, 1), got 1.0" in out.stderr and "Traceback" not in out.stderr


def test_training_on_trajectories_is_refused(tmp_path: Path) -> None:
    traj = tmp_path / "traj"
    made, out = _run(
        tmp_path / "runs",
        ["generate", "--transitions", "2", "--horizon", "2", "--out", str(traj)],
        ["train", "--data", str(traj), "--small", "--out", str(tmp_path / "m")],
    )
    assert made.returncode == 0, made.stderr
    assert out.returncode == 2
    assert "needs single-step transitions" in out.stderr and "Traceback" not in out.stderr


def test_corrupt_dataset_is_named(tmp_path: Path) -> None:
    data = tmp_path / "data"
    (made,) = _run(tmp_path / "made", ["generate", "--transitions", "4", "--out", str(data)])
    assert made.returncode == 0, made.stderr
    shard = next(data.glob("shard-*.npz"))
    shard.write_bytes(shard.read_bytes()[:500])
    train = ["train", "--data", str(data), "--small", "--out", str(tmp_path / "m")]
    # asked to, training skips it with a warning (here: the only shard, so nothing is left)
    out, skipping = _run(tmp_path / "runs", train, [*train, "--skip-corrupt"])
    assert out.returncode == 2
    assert f"{shard.name}: checksum mismatch" in out.stderr
    assert "skipping" in skipping.stderr and shard.name in skipping.stderr
    assert skipping.returncode == 2 and "no readable shards" in skipping.stderr
