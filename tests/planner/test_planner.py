"""The planner stage: methods, problem loading, planning from detected facts, execution, the
closed loop and its memory of hidden objects."""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest
import torch

from p2p_tamp.data.problems import SPLIT_SEEDS, generate_problems, load_problem_scene
from p2p_tamp.detect.detector import Detection
from p2p_tamp.optimise.cem import CemConfig, PredictedStep
from p2p_tamp.perception.observation import Observation
from p2p_tamp.planner import (
    PlanningProblem,
    PlanResult,
    PlanStatus,
    PlanStep,
    execute,
    get_method,
    load_planning_problem,
    method_names,
)
from p2p_tamp.planner import episode as episode_module
from p2p_tamp.planner.episode import (
    REPLAN_DISTANCE,
    look_into,
    predicted_clouds,
    run_episode,
    witness,
)
from p2p_tamp.planner.execution import run_step
from p2p_tamp.planner.methods import Method, register_method
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.records import StageSeconds
from p2p_tamp.rollout.strategies import rollout_strategies
from p2p_tamp.sim.catalogue import drawer_scene
from p2p_tamp.sim.environment import SHELF_LOW
from p2p_tamp.sim.generate import GENERALIZATION_SHIFTS
from p2p_tamp.sim.robot import SimRobot
from p2p_tamp.sim.scene import Scene, SceneError
from p2p_tamp.symbolic.bindings import bindings_path_for, load_bindings
from p2p_tamp.symbolic.pddl import PddlError, load_task
from p2p_tamp.symbolic.records import Fact, Goal, GroundAction, Skeleton
from p2p_tamp.translate import action_rows
from p2p_tamp.vocabulary import MAX_PARAMETERS
from tests.conftest import KITCHEN, PROBLEMS

ROOT = PROBLEMS.parent
PACKING = PROBLEMS / "test" / "packing" / "packing-1-0.pddl"  # mug_1: table -> shelf_low
DRAWER = PROBLEMS / "test" / "drawer" / "drawer-1-0.pddl"  # cylinder_1 in the open drawer_1
PAPER_METHODS = (
    "points2plans",
    "points2plans-geo",
    "points2plans-delta",
    "erdtransformer",
    "pairwise-rd",
    "greedy",
    "oracle",
)


@pytest.fixture(scope="module", autouse=True)
def _one_thread() -> Iterator[None]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the machine's cores are shared
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner(PlannerConfig(), ROOT / "learned_models")


def observe(scene: Scene) -> Observation:
    """The scene camera's observation of `scene` (raw form)."""
    with SimRobot(scene) as robot:
        return robot.observe()


# ----------------------------------------------------------------------------- methods
def test_the_seven_paper_methods_are_registered() -> None:
    assert method_names() == PAPER_METHODS
    for name in PAPER_METHODS:
        method = get_method(name)
        assert method.name == name
        assert (ROOT / "learned_models" / method.checkpoint / "config.json").is_file()
        assert method.rollout in rollout_strategies()
        assert method.optimiser in {"cem", "greedy", "oracle"}
    assert get_method("greedy").optimiser == "greedy" and get_method("oracle").optimiser == "oracle"


def test_unknown_method_and_duplicate_registration() -> None:
    with pytest.raises(ValueError, match="unknown method 'llm'; known: points2plans, ") as error:
        get_method("llm")
    assert "oracle" in str(error.value)
    with pytest.raises(ValueError, match="method 'greedy' is already registered"):
        register_method(Method("greedy", "delta", "commanded", "greedy", "again"))
    assert method_names() == PAPER_METHODS


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"method": "llm"}, "unknown method 'llm'"),
        ({"proposers": ("pddl", "nope")}, "unknown proposer 'nope'; known: "),
        ({"skeletons": 0}, "skeletons: must be at least 1"),
        ({"timeout": 0.0}, "timeout: must be positive"),
        ({"prefer": "best"}, "prefer: unknown 'best'; known: first, room"),
    ],
)
def test_planner_config_validation(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        PlannerConfig(**kwargs)  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- loading
def test_load_planning_problem(tmp_path: Path) -> None:
    problem = load_planning_problem(PACKING)
    assert problem.name == "packing-1-0"
    assert problem.task.domain_path.resolve() == KITCHEN.resolve()  # found upwards
    assert {o.name for o in load_problem_scene(PACKING).objects} == {"mug_1"}
    assert problem.static_facts() == {Fact("hand-empty"), Fact("container", ("bin_1",))}
    assert problem.true_geometric_facts() == {Fact("on", ("mug_1", "table"))}
    movable, drawers = problem.types_of(("mug_1", "shelf_low", "table"))
    assert movable.tolist() == [True, False, False] and not drawers.any()


def test_load_planning_problem_errors(tmp_path: Path) -> None:
    alone = tmp_path / "alone.pddl"
    shutil.copy(PACKING, alone)  # without its scene, and with no domains/ folder above
    shipped = load_planning_problem(alone)  # the shipped kitchen domain
    assert shipped.task.domain_path.read_text() == KITCHEN.read_text()
    elsewhere = tmp_path / "other.pddl"
    elsewhere.write_text(PACKING.read_text().replace("(:domain kitchen)", "(:domain pantry)"))
    with pytest.raises(
        PddlError, match=r"no domains/pantry\.pddl beside it or above, and no shipped domain"
    ):
        load_planning_problem(elsewhere)
    with pytest.raises(SceneError, match=r"alone\.scene\.json: cannot read"):
        load_problem_scene(alone)
    with pytest.raises(PddlError, match="file not found"):
        load_planning_problem(tmp_path / "missing.pddl")
    no_domain = tmp_path / "nodomain.pddl"
    no_domain.write_text("(define (problem p) (:objects a - movable) (:init) (:goal (and)))")
    with pytest.raises(PddlError, match=r"no \(:domain NAME\)"):
        load_planning_problem(no_domain)


# ----------------------------------------------------------------------------- planning
@dataclass(frozen=True)
class Planned:
    problem: PlanningProblem
    result: PlanResult
    leftovers: tuple[str, ...]  # temporary files and folders the call left behind


@pytest.fixture(scope="module")
def packing_plan(planner: Planner, tmp_path_factory: pytest.TempPathFactory) -> Planned:
    problem = load_planning_problem(PACKING)
    scratch = tmp_path_factory.mktemp("planner-tmp")
    with SimRobot(load_problem_scene(PACKING)) as robot, pytest.MonkeyPatch.context() as patch:
        patch.setattr(tempfile, "tempdir", str(scratch))  # where the call's temporary files go
        result = planner.plan(problem, robot.observe())
    return Planned(problem, result, tuple(sorted(p.name for p in scratch.iterdir())))


def _step_summary(result: PlanResult) -> list[tuple[str, str, str | None, tuple[float, ...]]]:
    return [(s.primitive, s.object, s.target, s.params) for s in result.plan]


@pytest.mark.slow
@pytest.mark.sim
def test_plan_and_execute_packing(packing_plan: Planned) -> None:
    problem, result = packing_plan.problem, packing_plan.result
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.score >= 0.9 and result.message == ""
    assert [(s.primitive, s.object, s.target) for s in result.plan] == [
        ("pick_and_place", "mug_1", "shelf_low")
    ]
    assert len(result.predicted) == len(result.plan)
    assert result.attempts and result.attempts[-1].status.value == "solved"
    assert result.names and result.initial_points.shape == (len(result.names), 128, 3)
    with SimRobot(load_problem_scene(PACKING)) as robot:
        outcome = execute(robot, problem, result)
        assert outcome.success, outcome.reason
        assert outcome.goal_missing == ()
        assert set(problem.task.goal().facts) <= set(outcome.final_facts)
        assert set(outcome.final_facts) == set(robot.world.pddl_facts()) | problem.static_facts()
    (step,) = outcome.steps
    assert step.error is not None and step.error < 0.05  # the prediction was close


@pytest.mark.slow
@pytest.mark.sim
def test_plan_result_to_dict_is_json(packing_plan: Planned) -> None:
    data = packing_plan.result.to_dict()
    again = json.loads(json.dumps(data))
    assert again == data
    assert data["status"] == "solved" and data["method"] == "points2plans"
    assert "initial_points" not in data
    assert data["plan"][0]["object"] == "mug_1" and len(data["plan"][0]["params"]) == 2
    assert {"fact", "probability"} <= set(data["detected"][0])
    assert data["attempts"][-1]["status"] == "solved"


@pytest.mark.slow
@pytest.mark.sim
def test_plan_leaves_no_temporary_files(packing_plan: Planned) -> None:
    assert packing_plan.leftovers == ()


@pytest.mark.slow
@pytest.mark.sim
def test_plans_from_detected_facts_not_from_init(
    packing_plan: Planned, planner: Planner, tmp_path: Path
) -> None:
    """A copy whose :init wrongly says mug_1 is already on shelf_low (the goal): a planner that
    read :init would find nothing to do; ours detects the mug on the table and plans as for the
    original problem."""
    wrong = tmp_path / "packing-1-0.pddl"
    text = PACKING.read_text()
    assert "(on mug_1 table)" in text
    wrong.write_text(text.replace("(on mug_1 table)", "(on mug_1 shelf_low) (on mug_1 shelf_high)"))
    shutil.copy(PACKING.with_name("packing-1-0.scene.json"), tmp_path)
    problem = load_planning_problem(wrong, KITCHEN)
    assert problem.true_geometric_facts() == {
        Fact("on", ("mug_1", "shelf_low")),
        Fact("on", ("mug_1", "shelf_high")),
    }
    with SimRobot(load_problem_scene(wrong)) as robot:
        result = planner.plan(problem, robot.observe())
    original = packing_plan.result
    assert result.status is PlanStatus.SOLVED
    assert result.detected == original.detected
    detected = {f.fact for f in result.detected}
    assert Fact("on", ("mug_1", "table")) in detected
    assert Fact("on", ("mug_1", "shelf_low")) not in detected
    assert _step_summary(result) == _step_summary(original)


@pytest.mark.slow
@pytest.mark.sim
@pytest.mark.parametrize("method", ["greedy", "oracle"])
def test_baselines_plan_and_execute(method: str) -> None:
    planner = Planner(PlannerConfig(method=method), ROOT / "learned_models")
    problem = load_planning_problem(PACKING)
    with SimRobot(load_problem_scene(PACKING)) as robot:
        result = planner.plan(problem, robot.observe(), truth=robot.truth())
        assert result.status is PlanStatus.SOLVED and result.method == method
        assert result.predicted == ()  # neither predicts with the model
        outcome = execute(robot, problem, result)
    assert outcome.success, outcome.reason
    ((primitive, obj, target, _),) = _step_summary(result)
    assert (primitive, obj, target) == ("pick_and_place", "mug_1", "shelf_low")


# ----------------------------------------------------------------------------- closed loop (real)
@pytest.mark.slow
@pytest.mark.sim
def test_closed_loop_episode_record(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(episode_module, "MAX_REPLANS", 1)  # bound the run time
    config = PlannerConfig(
        proposers=("pddl",), skeletons=2, cem=CemConfig(samples=48, iterations=2, elites=6)
    )
    planner = Planner(config, ROOT / "learned_models")
    problem = load_planning_problem(DRAWER)
    with SimRobot(load_problem_scene(DRAWER)) as robot:
        episode = run_episode(planner, problem, robot, execute_plan=True, closed_loop=True)
        final = set(robot.world.pddl_facts()) | problem.static_facts()
    assert episode.plan.status is PlanStatus.SOLVED
    execution = episode.execution
    assert execution is not None
    assert execution.replans == len(episode.replans) <= 1
    assert set(execution.final_facts) == final
    assert execution.goal_missing == tuple(sorted(problem.task.goal().facts - final))
    assert episode.success == execution.success
    assert execution.success == (execution.reason == "goal met")
    # what ran: a prefix of each plan in turn (at least the first step of every plan that was
    # replanned after; the last may have run none, if the loop stopped at it)
    executed = [s.step for s in execution.steps]
    plans = [episode.plan, *episode.replans]
    i = 0
    for n, plan in enumerate(plans):
        k = 0
        while i < len(executed) and k < len(plan.plan) and executed[i] == str(plan.plan[k]):
            i, k = i + 1, k + 1
        assert k >= 1 or n == len(plans) - 1, f"{plan.plan} did not run: executed {executed}"
    assert i == len(executed), executed
    assert executed, "nothing ran"


# ----------------------------------------------------------------------------- memory
DRAWER_TASK = """(define (problem drawer-memory) (:domain kitchen)
 (:objects box_1 cup_1 - movable drawer_1 - drawer table - fixed bin_1 - bin)
 (:init (hand-empty) (container drawer_1) (container bin_1) (opened drawer_1)
        (inside box_1 drawer_1) (on cup_1 table))
 (:goal (and (closed drawer_1) (inside cup_1 bin_1))))
"""


def catalogue_drawer_problem(tmp_path: Path, opening: float) -> tuple[PlanningProblem, Scene]:
    """The catalogue's drawer scene (box_1 in drawer_1, cup_1 on the table) and its problem."""
    path = tmp_path / "drawer-memory.pddl"
    path.write_text(DRAWER_TASK)
    task = load_task(KITCHEN, path)
    bindings = load_bindings(bindings_path_for(KITCHEN), task.problem)
    return PlanningProblem(task, bindings), drawer_scene(opening)


@pytest.mark.sim
def test_the_hybrid_rollout_sees_a_shut_drawer_open_once_it_is_pulled(
    planner: Planner, tmp_path: Path
) -> None:
    """A shut drawer's cloud, translated by the predicted opening, still reads as shut: the
    hybrid rollout gives the drawer the dynamics' latent, so `open` then `close` read right."""
    from p2p_tamp.optimise.evaluate import evaluate
    from p2p_tamp.rollout.strategies import rollout

    problem, scene = catalogue_drawer_problem(tmp_path, 0.0)
    skeleton = Skeleton((GroundAction("open", ("drawer_1",)), GroundAction("close", ("drawer_1",))))
    steps = problem.bindings.to_primitives(skeleton)
    observation = observe(scene)
    detection = planner.detect(problem, observation, seed=0)
    opt = planner.optimisation_problem(problem, detection, observation.scene_map, steps, [])
    d = detection.names.index("drawer_1")
    assert opt.clearance == planner.config.clearance
    assert (
        opt.drawers.tolist()
        == opt.shut_drawers.tolist()
        == [n == "drawer_1" for n in detection.names]
    )
    params = torch.zeros(2, 2, MAX_PARAMETERS)
    params[:, 0, 0] = steps[0].parameters[0].high  # open all the way
    params[:, 1, 0] = torch.tensor([steps[1].parameters[0].low, steps[1].parameters[0].high])
    relations = evaluate(planner.checkpoint.model, "hybrid", opt, params).rollout.relations
    opened = [r.get("drawer_open", d) for r in relations]
    assert float(opened[0][0]) < 0.5 and bool((opened[1] > 0.5).all())
    assert float(opened[2][0]) > 0.5 > float(opened[2][1])  # pushed back a little / all the way
    # Without it, the re-encoded translated copy reads as shut after the open.
    scene = detection.scene.expand(2)
    actions = action_rows(
        detection.names, [(s.primitive, s.obj, s.target) for s in opt.steps], params
    )
    plain = rollout(
        "hybrid", planner.checkpoint.model, scene.points, scene.mask, actions, scene.slots,
        detection.features,
    )  # fmt: skip
    assert bool((plain.relations[1].get("drawer_open", d) < 0.5).all())
    # A drawer seen open re-encodes as before: pushed shut, its copy reads as shut.
    ajar, ajar_scene = catalogue_drawer_problem(tmp_path, 0.2)
    ajar_view = observe(ajar_scene)
    seen_open = planner.detect(ajar, ajar_view, seed=0)
    (close,) = ajar.bindings.to_primitives(Skeleton((GroundAction("close", ("drawer_1",)),)))
    opt_open = planner.optimisation_problem(ajar, seen_open, ajar_view.scene_map, [close], [])
    assert opt_open.drawers.any() and not opt_open.shut_drawers.any()


@pytest.mark.sim
def test_witnessing_the_drawer_shut_remembers_what_is_inside(
    planner: Planner, tmp_path: Path
) -> None:
    opening = 0.2
    problem, scene = catalogue_drawer_problem(tmp_path, opening)
    (close,) = problem.bindings.to_primitives(Skeleton((GroundAction("close", ("drawer_1",)),)))
    with SimRobot(scene) as robot:
        seen = planner.detect(problem, robot.observe(), seed=0)
        memory = witness(planner, problem, robot, [(close, (opening,))])
        assert robot.world.drawer_opening < 0.01
    assert set(memory) == {"box_1"}  # the cup stays in view; the box is shut in
    before = seen.scene.points[0, seen.names.index("box_1")].numpy().mean(0)
    after = memory["box_1"].mean(0)
    # the box travels back (+y) with the drawer, as the model predicts it
    assert after[1] - before[1] > opening / 2 and abs(after[0] - before[0]) < 0.02


@pytest.mark.sim
def test_mask_noise_changes_what_the_planner_observes(planner: Planner, tmp_path: Path) -> None:
    problem, scene = catalogue_drawer_problem(tmp_path, 0.2)
    noisy = Planner(replace(planner.config, mask_kernel=10), ROOT / "learned_models")
    view = observe(scene)
    exact = planner.detect(problem, view, seed=0)
    again = planner.detect(problem, view, seed=0)
    blurred = noisy.detect(problem, view, seed=0)
    assert torch.equal(exact.scene.points, again.scene.points)
    assert bool(exact.scene.mask.equal(blurred.scene.mask))
    moved = (exact.scene.points[0] - blurred.scene.points[0]).norm(dim=-1).mean(-1)  # (M,)
    assert float(moved[exact.scene.mask[0]].max()) > 0.002  # some segment gained or lost rim
    cleaner = Planner(replace(noisy.config, clean_masks=True), ROOT / "learned_models")
    cleaned = cleaner.detect(problem, view, seed=0)

    def chamfer(a: Detection, b: Detection, name: str) -> float:
        i = a.names.index(name)
        d = torch.cdist(a.scene.points[0, i], b.scene.points[0, i])
        return float(d.min(0).values.mean() + d.min(1).values.mean())

    movable = [n for n, t in problem.task.objects().items() if t == "movable"]
    assert sum(chamfer(exact, cleaned, n) for n in movable) < sum(
        chamfer(exact, blurred, n) for n in movable
    )
    with pytest.raises(ValueError, match="mask_kernel"):
        PlannerConfig(mask_kernel=-1)


@pytest.mark.sim
def test_observe_memory_fills_in_a_hidden_object(planner: Planner, tmp_path: Path) -> None:
    opening = 0.2
    open_problem, open_scene = catalogue_drawer_problem(tmp_path, opening)
    seen = planner.detect(open_problem, observe(open_scene), seed=0)
    box = seen.names.index("box_1")
    assert bool(seen.scene.mask[0, box])
    # where box_1 is once the drawer is shut: its cloud moved back with the drawer (+y)
    remembered = seen.scene.points[0, box].numpy() + np.array([0.0, opening, 0.0], np.float32)

    closed_problem, closed_scene = catalogue_drawer_problem(tmp_path, 0.0)
    view = observe(closed_scene)
    blind = planner.detect(closed_problem, view, seed=0)
    recalled = planner.detect(closed_problem, view, seed=0, memory={"box_1": remembered})
    # memory is only used for what the camera cannot see
    visible_cup = blind.scene.points[0, blind.names.index("cup_1")].numpy()
    ignored = planner.detect(
        closed_problem, view, seed=0, memory={"cup_1": np.zeros_like(visible_cup)}
    )
    assert not bool(blind.scene.mask[0, box])
    assert all("box_1" not in f.fact.args for f in blind.facts)
    assert bool(recalled.scene.mask[0, box])
    np.testing.assert_array_equal(recalled.scene.points[0, box].numpy(), remembered)
    recalled_facts = {f.fact for f in recalled.facts}
    # the shipped model reads box_1 in the shut drawer (p ≈ 0.52 against the 0.5 threshold)
    assert Fact("inside", ("box_1", "drawer_1")) in recalled_facts
    # relations are decoded per pair: the other objects' facts are untouched by the memory
    others = {f.fact for f in blind.facts}
    assert {f for f in recalled_facts if "box_1" not in f.args} == others
    np.testing.assert_array_equal(
        ignored.scene.points[0, ignored.names.index("cup_1")].numpy(), visible_cup
    )


class ScriptedPlanner(Planner):
    """A planner whose plans are scripted; it records the memory each call was given and
    detects from the observation (with that memory) as the real planner does."""

    def __init__(self, script: Sequence[tuple[Sequence[PlanStep], Sequence[PredictedStep]]]):
        super().__init__(PlannerConfig(), ROOT / "learned_models")
        self.script = list(script)
        self.calls: list[tuple[dict[str, np.ndarray] | None, PlanResult]] = []

    def plan(
        self,
        problem: PlanningProblem,
        observation: Observation,
        *,
        memory: Mapping[str, np.ndarray] | None = None,
        truth: object = None,
        known: object = None,
    ) -> PlanResult:
        detection = self.detect(problem, observation, self.config.seed, memory)
        steps, predicted = self.script[len(self.calls)]
        result = PlanResult(
            PlanStatus.SOLVED,
            problem.name,
            "scripted",
            tuple(steps),
            tuple(predicted),
            1.0,
            "scripted",
            (),
            detection.facts,
            (),
            StageSeconds(),
            "",
            names=detection.names,
            initial_points=detection.scene.points[0].numpy().copy(),
            present=tuple(bool(v) for v in detection.scene.mask[0]),
        )
        self.calls.append((None if memory is None else dict(memory), result))
        return result


CLOSE = PlanStep("close", "drawer_1", None, (0.2,))
TOSS_CUP = PlanStep("pick_and_toss", "cup_1", "bin_1", (-0.6, -0.4))
BIN_SHIFT = (-0.95, 0.05, 0.0)  # cup_1 at (0.35, -0.45) into the bin at (-0.6, -0.4)


@pytest.mark.sim
def test_closed_loop_replans_with_the_predicted_cloud_of_a_hidden_object(tmp_path: Path) -> None:
    """Close the drawer (box_1 disappears), with a wrong prediction for cup_1 so the loop must
    replan: the replan gets box_1's predicted cloud as memory and sees box_1 through it."""
    problem, scene = catalogue_drawer_problem(tmp_path, 0.2)
    moved_box = (0.0, 0.2, 0.0)  # box_1 rides with the closing drawer
    first = (
        [CLOSE, TOSS_CUP],
        [
            PredictedStep(
                "close", {"drawer_1": moved_box, "box_1": moved_box, "cup_1": (0.1, 0, 0)}, (), 1
            ),
            PredictedStep("toss", {"cup_1": BIN_SHIFT}, (), 1),
        ],
    )
    replan = ([TOSS_CUP], [PredictedStep("toss", {"cup_1": BIN_SHIFT}, (), 1)])
    planner = ScriptedPlanner([first, replan])
    with SimRobot(scene) as robot:
        episode = run_episode(planner, problem, robot, execute_plan=True, closed_loop=True)
    assert len(planner.calls) == 2
    (memory0, result0), (memory1, result1) = planner.calls
    assert memory0 is None
    assert memory1 is not None and set(memory1) == {"box_1"}
    box = result0.names.index("box_1")
    expected = result0.initial_points[box] + np.array(moved_box, np.float32)
    np.testing.assert_allclose(memory1["box_1"], expected, atol=1e-6)
    np.testing.assert_allclose(result1.initial_points[box], expected, atol=1e-6)
    assert episode.replans == (result1,)
    assert episode.execution is not None
    assert [s.step for s in episode.execution.steps] == [str(CLOSE), str(TOSS_CUP)]
    assert episode.execution.replans == 1
    assert episode.execution.success, episode.execution.reason


@pytest.mark.sim
def test_closed_loop_memory_holds_only_objects_that_were_seen(tmp_path: Path) -> None:
    problem, scene = catalogue_drawer_problem(tmp_path, 0.0)  # box_1 shut in the drawer at first
    nudge = PlanStep("pick_and_place", "cup_1", "table", (0.3, -0.5))
    first = (
        [nudge, TOSS_CUP],
        [  # a wrong prediction for the nudge forces a replan
            PredictedStep("nudge", {"cup_1": (0.2, 0.0, 0.0)}, (), 1),
            PredictedStep("toss", {"cup_1": BIN_SHIFT}, (), 1),
        ],
    )
    replan = ([TOSS_CUP], [PredictedStep("toss", {"cup_1": BIN_SHIFT}, (), 1)])
    planner = ScriptedPlanner([first, replan])
    with SimRobot(scene) as robot:
        run_episode(planner, problem, robot, execute_plan=True, closed_loop=True)
    assert len(planner.calls) == 2
    memory = planner.calls[1][0]
    assert memory is not None and "box_1" not in memory


def test_a_partly_hidden_object_does_not_diverge_but_a_moved_one_does() -> None:
    """Closed loop's divergence: the half of the predicted cloud that is still in view is no
    divergence (its box centre is 2.5 cm off), the whole cloud 5 cm away along its length is."""
    rng = np.random.default_rng(0)
    predicted = rng.uniform((0.0, 0.0, 0.0), (0.1, 0.06, 0.08), size=(128, 3)).astype(np.float32)
    front = predicted[predicted[:, 0] < 0.05]
    half = np.resize(front, (128, 3))  # a cloud keeps P points; the hidden part's are resampled
    moved = predicted + np.float32([0.05, 0.0, 0.0])
    names, expected = ("box_1",), {"box_1": predicted}
    assert episode_module._divergence(names, half[None], [], expected) == 0.0
    assert episode_module._divergence(names, moved[None], [], expected) > REPLAN_DISTANCE
    assert episode_module._divergence(names, moved[None], ["box_1"], expected) == 0.0


def test_predicted_clouds() -> None:
    names = ("cup_1", "box_1", "table")
    initial = np.random.default_rng(0).normal(size=(3, 128, 3)).astype(np.float32)
    result = PlanResult(
        PlanStatus.SOLVED,
        "p",
        "m",
        (),
        (
            PredictedStep("one", {"cup_1": (0.1, 0.0, 0.0)}, (), 1.0),
            PredictedStep("two", {"cup_1": (0.1, 0.2, 0.0), "box_1": (0.0, 0.0, 0.3)}, (), 1.0),
        ),
        1.0,
        "",
        (),
        (),
        (),
        StageSeconds(),
        names=names,
        initial_points=initial,
        present=(True, True, True),
    )
    cases: list[tuple[int, dict[str, tuple[float, float, float]]]] = [
        (0, {}),
        (1, {"cup_1": (0.1, 0, 0)}),
        (2, {"cup_1": (0.1, 0.2, 0), "box_1": (0, 0, 0.3)}),
    ]
    for done, shifts in cases:
        clouds = predicted_clouds(result, done)
        assert set(clouds) == set(names)
        for i, name in enumerate(names):
            shift = np.array(shifts.get(name, (0.0, 0.0, 0.0)), np.float32)
            np.testing.assert_allclose(clouds[name], initial[i] + shift, atol=1e-6)


@pytest.mark.sim
def test_run_step_reports_the_drawer_motion_of_close() -> None:
    with SimRobot(drawer_scene(0.2)) as robot:
        origin = robot.positions()
        predicted = PredictedStep("close", {"drawer_1": (0.0, 0.2, 0.0)}, (), 1.0)
        outcome = run_step(robot, CLOSE, predicted, origin)
        assert robot.world.drawer_opening == pytest.approx(0.0, abs=1e-6)  # it did close
    assert outcome.actual[1] == pytest.approx(0.2, abs=0.01)
    assert outcome.error is not None and outcome.error < 0.01


def test_the_package_exports_the_names_not_their_modules() -> None:
    """Lazy exports: `execute` is the function even after its module was imported."""
    import types

    import p2p_tamp.planner as package

    for name in package.__all__:
        value = getattr(package, name)
        assert not isinstance(value, types.ModuleType), name
    assert package.execute is execute and callable(execute)


@pytest.mark.sim
def test_a_goal_the_detected_state_already_holds_is_planned_not_crashed(planner: Planner) -> None:
    """The pddl proposer's plan for a goal that holds is empty; it is skipped, and the next
    proposer's skeletons are optimised and scored by the model (no IndexError)."""
    problem = load_planning_problem(PACKING).with_goal(Goal.of([Fact("on", ("mug_1", "table"))]))
    result = planner.plan(problem, observe(load_problem_scene(PACKING)))
    assert result.status in (PlanStatus.SOLVED, PlanStatus.INFEASIBLE)
    assert all(a.skeleton for a in result.attempts)  # no empty skeleton was optimised
    assert {a.proposer for a in result.attempts} <= {"pddl", "enumerate"}


@pytest.mark.slow
@pytest.mark.sim
def test_what_the_drawer_walls_hide_is_seen_from_above(planner: Planner) -> None:
    """drawer-3-13: cylinder_1 and mesh_1 are shut in the drawer; cylinder_1 stays hidden by its
    walls even with the drawer open all the way. The first `open` shows mesh_1, so the planner
    replans (again up to an `open`: cylinder_1 is still unseen). That one shows nothing new from
    the scene's camera, so instead of making the same partial plan again the episode looks from
    above the drawer once, remembers cylinder_1's cloud from that view and plans the rest."""
    path = PROBLEMS / "test" / "drawer" / "drawer-3-13.pddl"
    problem = load_planning_problem(path)
    with SimRobot(load_problem_scene(path)) as robot:
        episode = run_episode(planner, problem, robot, execute_plan=True)
    assert not episode.plan.complete and [s.primitive for s in episode.plan.plan] == ["open"]
    partial, final = episode.replans
    assert not partial.complete and [s.primitive for s in partial.plan] == ["open"]
    cylinder = final.names.index("cylinder_1")
    assert final.complete and final.present[cylinder]
    assert episode.execution is not None and episode.execution.success
    assert [s.step.split("(")[0] for s in episode.execution.steps][:2] == ["open", "open"]


@pytest.mark.slow
@pytest.mark.sim
def test_a_goal_on_a_hidden_object_is_not_left_to_the_model(planner: Planner) -> None:
    """drawer-1-1: cylinder_1 is shut in the drawer; the goal puts it on the table and shuts the
    drawer. The model scores only what clouds show, so on its word the goal would hold after any
    skeleton that leaves the drawer shut (enumerate's first ones: it accepted a pick-and-place of
    nothing relevant). Only a skeleton reaching the goal symbolically is planned: up to `open`."""
    path = PROBLEMS / "test" / "drawer" / "drawer-1-1.pddl"
    problem = load_planning_problem(path)
    config = replace(planner.config, proposers=("enumerate",), skeletons=50)
    result = Planner(config, ROOT / "learned_models").plan(
        problem, observe(load_problem_scene(path))
    )
    assert result.status is PlanStatus.SOLVED and not result.complete
    assert [s.primitive for s in result.plan] == ["open"]
    assert all(a.reaches_goal for a in result.attempts)  # no other skeleton was optimised


@pytest.mark.sim
def test_look_into_finds_only_what_the_scene_camera_misses(planner: Planner) -> None:
    path = PROBLEMS / "test" / "drawer" / "drawer-3-13.pddl"
    problem = load_planning_problem(path)
    with SimRobot(load_problem_scene(path)) as robot:
        cabinet = robot.world.scene.environment.cabinet
        assert cabinet is not None
        robot.execute(PlanStep("open", "drawer_1", None, (cabinet.max_opening,)))
        observed = planner.detect(problem, robot.observe(), seed=0)
        seen = look_into(planner, problem, robot, 0, observed)
        truth = robot.positions()["cylinder_1"]
    shown = dict(zip(observed.names, observed.scene.mask[0].tolist(), strict=True))
    assert not shown["cylinder_1"] and shown["mesh_1"]
    assert set(seen) == {"cylinder_1"}
    centre = (seen["cylinder_1"].max(0) + seen["cylinder_1"].min(0)) / 2
    assert np.linalg.norm(centre[:2] - truth[:2]) < 0.05


@pytest.mark.sim
def test_a_shelf_the_view_half_hides_is_completed_from_the_map(
    planner: Planner, tmp_path: Path
) -> None:
    # The generalization suite's turned, raised camera sees the low shelf's front half only: the
    # high shelf hides the rest. Its observed footprint would leave four objects no room.
    (made,) = generate_problems(
        "packing", 4, SPLIT_SEEDS["test"], 1, tmp_path, start=10,
        shift=GENERALIZATION_SHIFTS["views"],
    )  # fmt: skip
    problem = load_planning_problem(made.pddl_path, KITCHEN)
    view = observe(load_problem_scene(made.pddl_path))
    detection = planner.detect(problem, view, seed=0)
    seen = planner.clouds(problem, view, seed=0).cloud(SHELF_LOW)[:, 1]
    lo, hi = view.scene_map.shelf_footprints()[SHELF_LOW]
    assert float(seen.max() - seen.min()) < 0.6 * (hi[1] - lo[1])
    # the model sees the board completed from the map
    completed = detection.scene.points[0, detection.names.index(SHELF_LOW), :, 1]
    assert float(completed.max() - completed.min()) > 0.9 * (hi[1] - lo[1])
    pick = GroundAction("pick", ("cup_1", "table"))
    steps = problem.bindings.to_primitives(
        Skeleton((pick, GroundAction("place", ("cup_1", SHELF_LOW))))
    )
    (place_step,) = planner.optimisation_problem(
        problem, detection, view.scene_map, steps, ()
    ).steps
    assert place_step.region is not None
    np.testing.assert_allclose(place_step.region.low, lo)
    np.testing.assert_allclose(place_step.region.high, hi)


@pytest.mark.sim
@pytest.mark.parametrize("name", ["packing/packing-4-1", "multi-retrieval/multi-retrieval-5-0"])
def test_the_training_view_of_the_shelves_is_not_completed(planner: Planner, name: str) -> None:
    # multi-retrieval-5-0: objects stand on a shelf and hide part of it, as in training
    path = PROBLEMS / "test" / f"{name}.pddl"
    problem = load_planning_problem(path)
    view = observe(load_problem_scene(path))
    clouds = planner.clouds(problem, view, seed=0)
    detection = planner.detect(problem, view, seed=0)
    seen = detection.scene.mask[0].numpy()
    # the movable objects' clouds are the extent decoder's to cut or fill (`crop_to_extents`)
    kinds = problem.task.objects()
    surfaces = np.array([n in clouds.names and kinds.get(n) != "movable" for n in detection.names])
    assert surfaces.sum() >= 3  # the table and both boards
    np.testing.assert_array_equal(
        detection.scene.points[0].numpy()[seen & surfaces],
        clouds.points[[clouds.names.index(n) for n in np.array(detection.names)[seen & surfaces]]],
    )
