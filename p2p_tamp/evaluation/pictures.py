"""Pictures of a scene as the model sees it: the camera image, its segmentation, and the per-object
point clouds (128 points each, world frame) coloured per segment with a legend of names.

Uses matplotlib's object API with the Agg canvas (no pyplot, no global backend switch), so it works
headless and in worker processes.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Final

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.perception.clouds import SceneClouds
from p2p_tamp.sim.environment import TABLE
from p2p_tamp.sim.scene import CameraSpec, Scene
from p2p_tamp.sim.world import Observation, World

#: Output size: three panels of PANEL_INCHES × PANEL_INCHES at DPI.
PANEL_INCHES: Final = 5.0
DPI: Final = 100
_BACKGROUND: Final = (1.0, 1.0, 1.0)


def picture_size() -> tuple[int, int]:
    """(width, height) in pixels of every picture written here."""
    return int(3 * PANEL_INCHES * DPI), int(PANEL_INCHES * DPI)


def segment_colors(n: int) -> np.ndarray:
    """(n, 3) float RGB in [0, 1], one distinct colour per segment (tab10, then tab20)."""
    from matplotlib import colormaps

    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    return np.array([cmap(i % cmap.N)[:3] for i in range(n)])


def render_scene_picture(
    source: Scene | str | Path,
    out_png: str | Path,
    camera: CameraSpec | None = None,
    *,
    seed: int = 0,
) -> Path:
    """Write a PNG of ``source`` (a Scene, a ``.scene.json``, or a problem ``.pddl`` with its scene
    beside it) seen from ``camera`` (default: the scene's): RGB | segmentation | point clouds.

    ``seed`` drives the farthest-point sampling start. Returns the path written; the size is
    :func:`picture_size`. Raises SceneError for a missing or invalid scene file.
    """
    scene = source if isinstance(source, Scene) else load_problem_scene(source)
    with World(scene) as world:
        obs = world.render(camera)
        clouds = world.observe(np.random.default_rng(seed), camera, on_empty="flag")
    spec = camera if camera is not None else scene.camera
    assert spec is not None  # validated scenes always have one
    colors = segment_colors(len(clouds.names))

    width, height = picture_size()
    fig = Figure(figsize=(width / DPI, height / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    ax_rgb = fig.add_subplot(1, 3, 1)
    ax_rgb.imshow(obs.rgb)
    ax_rgb.set_title(f"{scene.name}: camera {spec.width}×{spec.height}")
    ax_rgb.set_axis_off()
    ax_seg = fig.add_subplot(1, 3, 2)
    ax_seg.imshow(_segmentation_image(obs, colors))
    ax_seg.set_title("segmentation")
    ax_seg.set_axis_off()
    # A 3-D Axes (mpl_toolkits ships no type information, hence Any).
    ax_pts: Any = fig.add_subplot(1, 3, 3, projection="3d")
    _plot_clouds(ax_pts, clouds, colors, spec)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.02, top=0.92, wspace=0.05)
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=DPI)
    return out


def _segmentation_image(obs: Observation, colors: np.ndarray) -> np.ndarray:
    """(H, W, 3) float image: each segment in its colour, everything else white."""
    image = np.empty((*obs.seg.shape, 3))
    image[:] = _BACKGROUND
    hit = obs.seg >= 0
    image[hit] = colors[obs.seg[hit]]
    return image


def _plot_clouds(ax: Any, clouds: SceneClouds, colors: np.ndarray, camera: CameraSpec) -> None:
    """Scatter each valid cloud in its colour, viewed from the camera's direction, equal axes.

    The axes frame the objects, shelves and drawer: the table cloud spans metres and would shrink
    everything else to a few pixels, so its points outside that frame are left out.
    """
    valid = [i for i in range(len(clouds.names)) if clouds.valid[i]]
    framed = [i for i in valid if clouds.names[i] != TABLE] or valid
    lo = hi = np.zeros(3)
    if framed:
        pts = clouds.points[framed].reshape(-1, 3)
        centre = (pts.min(axis=0) + pts.max(axis=0)) / 2
        half = max(float((pts.max(axis=0) - pts.min(axis=0)).max()) / 2 + 0.05, 0.1)
        lo, hi = centre - half, centre + half
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect((1.0, 1.0, 1.0))
    for i, name in enumerate(clouds.names):
        if not clouds.valid[i]:
            ax.scatter([], [], [], color=colors[i], label=f"{name} (not visible)")
            continue
        pts = clouds.points[i]
        pts = pts[np.all((pts >= lo) & (pts <= hi), axis=1)] if framed else pts
        ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=5, color=colors[i], label=name)
    view = np.asarray(camera.eye) - np.asarray(camera.target)
    ax.view_init(
        elev=math.degrees(math.atan2(view[2], math.hypot(view[0], view[1]))),
        azim=math.degrees(math.atan2(view[1], view[0])),
    )
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(f"point clouds ({clouds.points.shape[1]} points each)")
    ax.legend(loc="upper left", fontsize=7, markerscale=2.5, framealpha=0.8)
