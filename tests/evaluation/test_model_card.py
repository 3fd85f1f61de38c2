"""Model cards never print absolute paths: a card must not name the machine it was made on."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from p2p_tamp.evaluation.model_card import model_card, shown_path
from tests.conftest import MACHINE_PATH, ROOT

SHIPPED = sorted(p.parent for p in (ROOT / "learned_models").glob("*/config.json"))


def test_shown_path(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.chdir(tmp_path)
    assert shown_path("data/train") == "data/train"
    assert shown_path(tmp_path / "data" / "train") == "data/train"
    assert shown_path("/elsewhere/datasets_v2/train") == "train"


def test_card_shows_paths_relative(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    repo, model = tmp_path / "repo", tmp_path / "repo" / "models" / "delta"
    model.mkdir(parents=True)
    shutil.copy(ROOT / "learned_models" / "delta" / "metrics.json", model)
    (model / "weights.pt").write_bytes(b"\0" * 1000)
    config = json.loads((ROOT / "learned_models" / "delta" / "config.json").read_text())
    config["extra"]["train"]["data"] = "/machine/datasets/train"  # gone, outside the repository
    config["extra"]["init"]["directory"] = str(model)
    (model / "config.json").write_text(json.dumps(config))
    monkeypatch.chdir(repo)
    command = f"p2p eval-model --model {model} --calibrate=/machine/val --card"
    card = model_card(model, {}, command)
    assert "/machine" not in card and str(tmp_path) not in card
    assert "Run 3 (its weights were then in `models/delta`):" in card
    assert "- data: `train`" in card
    assert "`p2p eval-model --model models/delta --calibrate=val --card`" in card


@pytest.mark.parametrize("directory", SHIPPED, ids=lambda p: p.name)
def test_shipped_cards_cite_no_absolute_path(directory: Path) -> None:
    for name in ("MODEL_CARD.md", "config.json", "metrics.json", "eval.json"):
        text = (directory / name).read_text()
        assert not MACHINE_PATH.search(text), f"{directory.name}/{name}"
