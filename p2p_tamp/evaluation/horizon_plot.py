"""The paper's results figure, panels c–d, from `p2p eval-model` reports: per horizon h, the median
position error (cm) of the movable objects and the spatial + feasibility F1, one line per model and
rollout strategy (hybrid solid, latent dashed).

Uses matplotlib's object API with the Agg canvas (no pyplot), so it works headless.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Final

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from p2p_tamp.evaluation.model_card import EVAL_FILE

_STYLES: Final = {"hybrid": "-", "latent": "--"}


def read_report(path: Path | str) -> tuple[str, dict[str, Any]]:
    """(label, multi-step report) from a checkpoint directory (its eval.json) or a report file.

    The label is the checkpoint's directory name (the file's stem for another report file); the
    report is that of the first trajectory dataset evaluated. Raises ValueError naming the file
    when it holds no multi-step evaluation.
    """
    path = Path(path)
    file = path / EVAL_FILE if path.is_dir() else path
    try:
        report = json.loads(file.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{file}: not a JSON eval-model report ({error})") from None
    horizons = report.get("multi_step") if isinstance(report, dict) else None
    if not horizons:
        raise ValueError(
            f"{file}: no multi-step evaluation (run p2p eval-model with --data on a trajectory "
            "dataset, made by p2p generate --horizon H)"
        )
    label = file.parent.name if file.name == EVAL_FILE else file.stem
    return label, next(iter(horizons.values()))


def plot_horizons(reports: Mapping[str, Mapping[str, Any]], out: Path | str) -> Path:
    """Write the two-panel horizon figure for `reports` (label -> multi-step report) to `out`."""
    if not reports:
        raise ValueError("no reports to plot")
    figure = Figure(figsize=(11, 4.2), dpi=100)
    FigureCanvasAgg(figure)
    error_ax, f1_ax = figure.subplots(1, 2)
    colours = [f"C{i}" for i in range(len(reports))]
    for colour, (label, report) in zip(colours, reports.items(), strict=True):
        for strategy, style in _STYLES.items():
            rows = report.get(strategy)
            if not rows:
                continue
            h = [row["h"] for row in rows]
            name = f"{label} {strategy}"
            error_ax.plot(
                h, [row["position_error_cm_median"] for row in rows], style, c=colour, label=name
            )
            f1_ax.plot(
                h, [row["f1_spatial_feasibility"] for row in rows], style, c=colour, label=name
            )
    error_ax.set(
        xlabel="horizon h (steps)", ylabel="median position error (cm)", title="position error"
    )
    f1_ax.set(xlabel="horizon h (steps)", ylabel="F1", title="spatial + feasibility F1")
    for ax in (error_ax, f1_ax):
        ax.grid(alpha=0.3)
    f1_ax.legend(fontsize="small", loc="lower left")
    figure.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out)
    return out
