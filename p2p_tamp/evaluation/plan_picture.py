"""Picture of a plan: the initial camera image | the predicted final clouds (each observed cloud
moved by the plan's predicted displacements, faint where it started) | the executed final image."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from p2p_tamp.evaluation.pictures import DPI, picture_size, segment_colors
from p2p_tamp.planner.episode import predicted_clouds
from p2p_tamp.planner.records import PlanResult

#: Left out of the 3D panel: a table cloud would dwarf the objects.
TABLE = "table"


def plan_picture(
    result: PlanResult,
    initial_rgb: np.ndarray | None,
    final_rgb: np.ndarray | None,
    out_png: Path,
) -> Path:
    """Write the three-panel PNG; `initial_rgb` None when the observation had no colour image
    (clouds or depth from files), `final_rgb` None when the plan was not executed."""
    width, height = picture_size()
    fig = Figure(figsize=(width / DPI, height / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 3, 1)
    if initial_rgb is not None:
        ax.imshow(initial_rgb)
    else:
        ax.text(0.5, 0.5, "no colour image", ha="center", va="center")
    ax.set_title(f"{result.problem}: initial")
    ax.set_axis_off()
    ax3: Any = fig.add_subplot(1, 3, 2, projection="3d")
    colors = segment_colors(len(result.names))
    after = predicted_clouds(result, len(result.predicted)) if result.plan else {}
    framed = [i for i, n in enumerate(result.names) if n != TABLE]
    if framed:
        pts = result.initial_points[framed].reshape(-1, 3)
        pts = np.concatenate(
            [pts, *(after[result.names[i]] for i in framed if result.names[i] in after)]
        )
        lo, hi = pts.min(0), pts.max(0)
        centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2 + 0.05, 0.1)
        lo, hi = centre - half, centre + half
        ax3.set_xlim(lo[0], hi[0])
        ax3.set_ylim(lo[1], hi[1])
        ax3.set_zlim(lo[2], hi[2])
        for i, name in enumerate(result.names):
            if name == TABLE:
                continue
            start = result.initial_points[i]
            end = after.get(name, start)
            if not np.allclose(start, end):
                ax3.scatter(*start.T, s=2, color=colors[i], alpha=0.15)
            ax3.scatter(*end.T, s=4, color=colors[i], label=name)
        ax3.view_init(elev=35, azim=-90)
        ax3.legend(loc="upper left", fontsize=7, markerscale=2.5, framealpha=0.8)
    ax3.set_title(f"predicted (score {result.score:.2f})")
    ax = fig.add_subplot(1, 3, 3)
    if final_rgb is not None:
        ax.imshow(final_rgb)
        ax.set_title("executed")
    else:
        ax.text(0.5, 0.5, "not executed", ha="center", va="center")
    ax.set_axis_off()
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.02, top=0.92, wspace=0.05)
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=DPI)
    return out
