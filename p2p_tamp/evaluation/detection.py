"""Fact-level detection accuracy over a catalogue: every problem's scene observed through its
camera, facts detected from the clouds, compared with the problem's `:init` (the true geometry).
Micro-averaged precision and recall per family and per predicate, for the model's facts alone and
with the facts the planner adds from the map (on the table when the table is not segmented)."""

from __future__ import annotations

import sys
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.detect.detector import compare_facts
from p2p_tamp.detect.state import map_support_facts
from p2p_tamp.planner.plan import Planner
from p2p_tamp.planner.problem import load_planning_problem
from p2p_tamp.progress import ProgressBar
from p2p_tamp.sim.robot import SimRobot


def _ratio(num: int, den: int) -> float | None:
    return round(num / den, 4) if den else None


def detection_report(
    planner: Planner, problems: Sequence[Path], stream: TextIO | None = sys.stderr
) -> dict[str, Any]:
    """{family: {precision, recall, facts, problems, hidden, per_predicate}}, plus "all"."""
    counts: dict[str, dict[str, list[int]]] = defaultdict(lambda: defaultdict(lambda: [0, 0, 0]))
    seen: dict[str, int] = defaultdict(int)
    hidden: dict[str, int] = defaultdict(int)
    bar = ProgressBar(len(problems), "detect", stream)
    for n, path in enumerate(problems, 1):
        problem = load_planning_problem(path)
        family = path.parent.name
        with SimRobot(load_problem_scene(path)) as robot:
            observation = robot.observe()
        detection = planner.detect(problem, observation, 0)
        model = {f.fact for f in detection.facts}
        scene = detection.scene
        objects = problem.task.objects()
        with_map = model | map_support_facts(
            detection.names,
            scene.points[0].numpy(),
            scene.mask[0].numpy(),
            observation.scene_map,
            objects,
            model,
        )
        truth = problem.true_geometric_facts()
        for key in (family, "all"):
            seen[key] += 1
            hidden[key] += int((~scene.mask[0]).sum())
            diff = compare_facts(model, truth)
            for facts, slot in ((diff.matched, 0), (diff.missing, 1), (diff.spurious, 2)):
                for fact in facts:
                    counts[key][fact.predicate][slot] += 1
                    counts[key]["*"][slot] += 1
            diff = compare_facts(with_map, truth)
            for facts, slot in ((diff.matched, 0), (diff.missing, 1), (diff.spurious, 2)):
                counts[key]["+map"][slot] += len(facts)
        bar.update(n, problem.name)
    report: dict[str, Any] = {}
    for key, per in counts.items():
        tp, fn, fp = per["*"]
        mtp, mfn, mfp = per["+map"]
        report[key] = {
            "precision_with_map": _ratio(mtp, mtp + mfp),
            "recall_with_map": _ratio(mtp, mtp + mfn),
            "problems": seen[key],
            "hidden_segments": hidden[key],
            "true_facts": tp + fn,
            "precision": _ratio(tp, tp + fp),
            "recall": _ratio(tp, tp + fn),
            "per_predicate": {
                p: {
                    "precision": _ratio(c[0], c[0] + c[2]),
                    "recall": _ratio(c[0], c[0] + c[1]),
                    "true": c[0] + c[1],
                }
                for p, c in sorted(per.items())
                if p not in ("*", "+map")
            },
        }
    return report
