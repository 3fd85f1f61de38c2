"""Scene pictures: a PNG of camera image, segmentation and point clouds is written and not blank."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from p2p_tamp.evaluation.pictures import picture_size, render_scene_picture
from p2p_tamp.sim.catalogue import shelf_scene
from p2p_tamp.sim.scene import SceneError
from tests.conftest import PROBLEMS


@pytest.mark.sim
@pytest.mark.parametrize("family", ["retrieval", "drawer"])
def test_picture_of_a_problem_is_written_and_not_blank(tmp_path: Path, family: str) -> None:
    problem = sorted((PROBLEMS / "train" / family).glob("*.pddl"))[-1]
    out = render_scene_picture(problem, tmp_path / "pics" / "scene.png")
    assert out == tmp_path / "pics" / "scene.png"
    image = np.asarray(Image.open(out).convert("RGB"))
    width, height = picture_size()
    assert image.shape == (height, width, 3)
    colors = np.unique(image.reshape(-1, 3), axis=0)
    assert len(colors) > 200  # a rendered scene, eight segment colours, anti-aliased text
    # Every panel has content: none of the three thirds is a single colour.
    for panel in np.array_split(image, 3, axis=1):
        assert len(np.unique(panel.reshape(-1, 3), axis=0)) > 20


@pytest.mark.sim
def test_picture_of_a_scene_object_and_of_a_scene_file(tmp_path: Path) -> None:
    a = render_scene_picture(shelf_scene(), tmp_path / "a.png")
    scene_file = sorted((PROBLEMS / "train" / "packing").glob("*.scene.json"))[0]
    b = render_scene_picture(scene_file, tmp_path / "b.png")
    assert Image.open(a).size == Image.open(b).size == picture_size()


def test_missing_scene_is_refused(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match="cannot read"):
        render_scene_picture(tmp_path / "none.pddl", tmp_path / "x.png")
