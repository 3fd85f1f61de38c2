"""The interactive 3D view of a plan: one self-contained HTML page (no server, no network).

It shows the observed clouds (one colour per object, names on hover) and the map's boxes; a
step control (range input and play button) moves through the plan: the clouds the hybrid
rollout predicts after each step (each observed cloud moved by its predicted displacement since
the observation, `PredictedStep.displacements`, which is how the rollout moves them) and, when
the plan was executed, the clouds moved by the true displacements, with each step's error; the
detected facts with their probabilities, each step's predicted facts and goal score, and every
skeleton tried with its best score and the constraints that rejected it.

The page is plotly.js's 3D bundle (`assets/`, the npm package plotly.js-gl3d-dist-min, 1.75 MB:
orbit, hover, frames and their animation without any WebGL of ours) and the figure as JSON.
`ViewData` is what `p2p plan --out` stores in plan.json under "view", so that `p2p view DIR`
writes the page again without planning.
"""

from __future__ import annotations

import html
import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Final

import numpy as np

from p2p_tamp.perception.scene_map import MapBox, SceneMap
from p2p_tamp.planner.records import ExecutionResult, PlanResult

BUNDLE: Final = "plotly-gl3d-4.1.1.min.js"
#: Object colours (matplotlib's tab10), by position in the observation.
COLOURS: Final = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                  "#7f7f7f", "#bcbd22", "#17becf")  # fmt: skip
Clouds = dict[str, np.ndarray]  # name → (N, 3) float32, world frame, metres


@dataclass(frozen=True)
class StepView:
    """One step of the plan: the clouds predicted after it (every object), the executed ones
    (None when not executed) and the step's error (m, the moved object's predicted against
    true displacement), the facts decoded there (fact, probability) and the goal score."""

    label: str
    predicted: Clouds
    executed: Clouds | None
    error: float | None
    facts: tuple[tuple[str, float], ...]
    score: float


@dataclass(frozen=True)
class ViewData:
    """Everything the page shows. observed: the clouds the plan was made from (seen ones only);
    detected: (fact, probability); attempts: (skeleton, proposer, why) per skeleton tried."""

    problem: str
    status: str
    message: str
    observed: Clouds
    boxes: tuple[MapBox, ...]
    steps: tuple[StepView, ...]
    detected: tuple[tuple[str, float], ...]
    attempts: tuple[tuple[str, str, str], ...]
    executed: str  # "" when not executed, else the execution's outcome in words

    def to_dict(self) -> dict[str, Any]:
        def clouds(c: Clouds | None) -> dict[str, list[float]] | None:
            return None if c is None else {k: floats(v) for k, v in c.items()}  # (N·3,) each

        return {
            "problem": self.problem,
            "status": self.status,
            "message": self.message,
            "observed": clouds(self.observed),
            "boxes": [
                {"name": b.name, "cls": b.cls, "centre": b.centre, "size": b.size}
                for b in self.boxes
            ],
            "steps": [
                {
                    "label": s.label,
                    "predicted": clouds(s.predicted),
                    "executed": clouds(s.executed),
                    "error": s.error,
                    "facts": [list(f) for f in s.facts],
                    "score": s.score,
                }
                for s in self.steps
            ],
            "detected": [list(f) for f in self.detected],
            "attempts": [list(a) for a in self.attempts],
            "executed": self.executed,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ViewData:
        def clouds(c: dict[str, Any] | None) -> Clouds | None:
            if c is None:
                return None
            return {k: np.asarray(v, np.float32).reshape(-1, 3) for k, v in c.items()}

        observed = clouds(data["observed"])
        assert observed is not None
        return cls(
            data["problem"],
            data["status"],
            data["message"],
            observed,
            tuple(
                MapBox(b["name"], b["cls"], tuple(b["centre"]), tuple(b["size"]))
                for b in data["boxes"]
            ),
            tuple(
                StepView(
                    s["label"],
                    clouds(s["predicted"]) or {},
                    clouds(s["executed"]),
                    s["error"],
                    tuple((f, float(p)) for f, p in s["facts"]),
                    float(s["score"]),
                )
                for s in data["steps"]
            ),
            tuple((f, float(p)) for f, p in data["detected"]),
            tuple((a, b, c) for a, b, c in data["attempts"]),
            data["executed"],
        )


def view_data(
    result: PlanResult, execution: ExecutionResult | None = None, scene_map: SceneMap | None = None
) -> ViewData:
    """The page's data from a plan (and its execution, and the map it was planned with)."""
    observed = {
        name: np.asarray(result.initial_points[i], np.float32)
        for i, name in enumerate(result.names)
        if i < len(result.present) and result.present[i]
    }
    moved: dict[str, np.ndarray] = {}  # the true displacement of each object since the start
    steps = []
    outcomes = execution.steps if execution is not None else ()
    for t, predicted in enumerate(result.predicted):
        shifted = {
            name: points
            + np.asarray(predicted.displacements.get(name, (0.0, 0.0, 0.0)), np.float32)
            for name, points in observed.items()
        }
        executed, error = None, None
        if t < len(outcomes):
            outcome = outcomes[t]
            moved[outcome.object] = np.asarray(outcome.actual, np.float32)
            executed = {n: p + moved.get(n, np.zeros(3, np.float32)) for n, p in observed.items()}
            error = outcome.error
        facts = tuple((str(f.fact), round(float(f.probability), 3)) for f in predicted.facts)
        steps.append(StepView(predicted.step, shifted, executed, error, facts, predicted.score))
    return ViewData(
        result.problem,
        result.status.value,
        result.message,
        observed,
        scene_map.boxes if scene_map is not None else (),
        tuple(steps),
        tuple((str(f.fact), round(float(f.probability), 3)) for f in result.detected),
        tuple((a.skeleton, a.proposer, a.why()) for a in result.attempts),
        ""
        if execution is None
        else ("succeeded" if execution.success else f"failed: {execution.reason}"),
    )


def floats(values: np.ndarray) -> list[float]:
    """float32 values as the shortest decimals that read back as the same float32 (JSON of
    float32 → float64 would print 17 digits of noise, JSON of rounded values would not be the
    clouds)."""
    return [float(str(v)) for v in values.astype(np.float32).ravel()]


def _points(points: np.ndarray) -> dict[str, list[float]]:
    return {axis: floats(points[:, i]) for i, axis in enumerate("xyz")}


def _cloud(name: str, points: np.ndarray, colour: str, kind: str, group: str) -> dict[str, Any]:
    marker = {"observed": ("circle", 2.5, 0.9), "predicted": ("diamond", 2.5, 0.55),
              "executed": ("x", 2.5, 0.8)}[kind]  # fmt: skip
    return {
        "type": "scatter3d",
        "mode": "markers",
        "name": f"{name} ({kind})",
        "legendgroup": group,
        "hovertext": name,
        "hoverinfo": "text",
        "marker": {"symbol": marker[0], "size": marker[1], "opacity": marker[2], "color": colour},
        **_points(points),
    }


def _wireframe(boxes: tuple[MapBox, ...]) -> dict[str, Any]:
    """The map's boxes as one line trace (NaN-free: None separates the edges)."""
    xs: list[float | None] = []
    ys: list[float | None] = []
    zs: list[float | None] = []
    texts: list[str | None] = []
    corners = np.array([[i, j, k] for i in (-0.5, 0.5) for j in (-0.5, 0.5) for k in (-0.5, 0.5)])
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    for box in boxes:
        points = np.asarray(box.centre) + corners * np.asarray(box.size)
        for a, b in edges:
            for p in (points[a], points[b]):
                xs.append(round(float(p[0]), 4))
                ys.append(round(float(p[1]), 4))
                zs.append(round(float(p[2]), 4))
                texts.append(f"{box.name} ({box.cls})")
            xs.append(None)
            ys.append(None)
            zs.append(None)
            texts.append(None)
    return {"type": "scatter3d", "mode": "lines", "name": "map", "x": xs, "y": ys, "z": zs,
            "hovertext": texts, "hoverinfo": "text",
            "line": {"color": "#999999", "width": 2}}  # fmt: skip


def _moves(name: str, step: StepView, observed: np.ndarray) -> bool:
    clouds = [step.predicted] + ([step.executed] if step.executed is not None else [])
    return any(not np.array_equal(c[name], observed) for c in clouds)


def figure(data: ViewData) -> dict[str, Any]:
    """The plotly figure: observed clouds and the map (fixed), predicted and executed clouds of
    the objects that move (one trace per object each, their points replaced by each frame);
    frame k is the state after step k, frame 0 the observation."""
    names = list(data.observed)
    colour = {n: COLOURS[i % len(COLOURS)] for i, n in enumerate(names)}
    traces = [_cloud(n, data.observed[n], colour[n], "observed", n) for n in names]
    if data.boxes:
        traces.append(_wireframe(data.boxes))
    first = len(traces)
    executed = any(s.executed is not None for s in data.steps)
    kinds = ["predicted", "executed"] if executed else ["predicted"]
    moving = [n for n in names if any(_moves(n, s, data.observed[n]) for s in data.steps)]
    for kind in kinds:
        traces += [_cloud(n, data.observed[n], colour[n], kind, n) for n in moving]
    frames = []
    for k in range(len(data.steps) + 1):
        state: list[dict[str, Any]] = []
        for kind in kinds:
            for n in moving:
                if k == 0:
                    points = data.observed[n]
                else:
                    step = data.steps[k - 1]
                    clouds = step.predicted if kind == "predicted" else step.executed
                    points = (clouds or data.observed)[n]
                state.append(_points(points))
        frames.append(
            {"name": str(k), "data": state, "traces": list(range(first, first + len(state)))}
        )
    layout = {
        "scene": {"aspectmode": "data", "xaxis": {"title": {"text": "x (m)"}},
                  "yaxis": {"title": {"text": "y (m)"}}, "zaxis": {"title": {"text": "z (m)"}}},
        "margin": {"l": 0, "r": 0, "t": 0, "b": 0},
        "legend": {"itemsizing": "constant"},
        "uirevision": "keep",  # the camera stays where the user turned it
    }  # fmt: skip
    return {"data": traces, "layout": layout, "frames": frames}


def _table(rows: list[tuple[str, ...]], header: tuple[str, ...]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in rows
    )
    return f"<table><tr>{head}</tr>{body}</table>"


def _panels(data: ViewData) -> list[str]:
    """Per frame, the HTML shown beside the plot."""
    detected = _table([(f, f"{p:.3f}") for f, p in data.detected], ("detected fact", "p"))
    panels = [f"<h3>Observation</h3>{detected}"]
    for k, step in enumerate(data.steps, 1):
        error = "" if step.error is None else f"; executed error {100 * step.error:.1f} cm"
        facts = _table([(f, f"{p:.3f}") for f, p in step.facts], ("predicted fact", "p"))
        panels.append(
            f"<h3>Step {k}: {html.escape(step.label)}</h3>"
            f"<p>goal score {step.score:.3f}{html.escape(error)}</p>{facts}"
        )
    return panels


PAGE: Final = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 0.6em; }}
#main {{ display: flex; gap: 1em; }} #plan {{ flex: 3; height: 78vh; min-width: 0; }}
#side {{ flex: 1; overflow-y: auto; max-height: 78vh; font-size: 0.85em; }}
table {{ border-collapse: collapse; }} td, th {{ border: 1px solid #ccc; padding: 2px 5px; }}
#controls {{ margin: 0.4em 0; }} #step {{ width: 50%; vertical-align: middle; }}
</style>
<script>{bundle}</script></head>
<body>
<h2>{title}</h2>
<p>{summary}</p>
<div id="controls"><button id="play" type="button">play</button>
<input id="step" type="range" min="0" max="{last}" value="0" aria-label="step">
<span id="label">observation</span></div>
<div id="main"><div id="plan"></div><div id="side"></div></div>
<h3>Skeletons tried</h3>
{attempts}
<script>
const figure = {figure};
const panels = {panels};
const labels = {labels};
const plot = document.getElementById("plan");
const slider = document.getElementById("step");
function show(k) {{
  slider.value = k;
  document.getElementById("label").textContent = labels[k];
  document.getElementById("side").innerHTML = panels[k];
  return Plotly.animate(plot, [String(k)], {{mode: "immediate",
    frame: {{duration: 0, redraw: true}}, transition: {{duration: 0}}}});
}}
slider.addEventListener("input", () => show(Number(slider.value)));
document.getElementById("play").addEventListener("click", async () => {{
  for (let k = 0; k <= {last}; k++) {{
    await show(k);
    await new Promise((done) => setTimeout(done, 700));
  }}
}});
Plotly.newPlot(plot, figure).then(() => show(0)).then(() => {{ window.planReady = true; }});
</script>
</body></html>
"""


def page(data: ViewData) -> str:
    """The whole page as text."""
    bundle = resources.files("p2p_tamp.evaluation").joinpath("assets", BUNDLE).read_text()
    labels = ["observation"] + [f"after step {k}: {s.label}" for k, s in enumerate(data.steps, 1)]
    summary = f"{data.status}" + (f": {data.message}" if data.message else "")
    if data.executed:
        summary += f"; executed: {data.executed}"
    attempts = _table(list(data.attempts), ("skeleton", "proposer", "why"))

    def script_json(value: Any) -> str:  # safe inside <script>: no "</" can close it
        return json.dumps(value, separators=(",", ":")).replace("</", "<\\/")

    return PAGE.format(
        title=html.escape(f"{data.problem}: plan"),
        summary=html.escape(summary),
        bundle=bundle,
        last=len(data.steps),
        attempts=attempts,
        figure=script_json(figure(data)),
        panels=script_json(_panels(data)),
        labels=script_json(labels),
    )


def write_page(data: ViewData, path: Path | str) -> Path:
    path = Path(path)
    path.write_text(page(data), encoding="utf-8")
    return path
