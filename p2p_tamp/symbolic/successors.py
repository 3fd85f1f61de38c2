"""Applicable actions and successor states with pddlgym, for the enumeration proposer.

pddlgym evaluates typed STRIPS with negative preconditions in pure Python (its "csp" mode); anything
richer (quantifiers, disjunctions, conditional effects) sends it to a SWI-Prolog subprocess or fails
to parse. Domains that are plain STRIPS (the IPC classics) are loaded as they are. Richer domains,
such as our kitchen domain, are first compiled by unified-planning (quantifiers removed, grounded,
conditional effects and disjunctions removed) and written back as PDDL, so pddlgym sees an
equivalent grounded STRIPS task; ground action names are mapped back to the original actions.

Replaying one given sequence (`TransitionModel.replay`, the proposers' precondition check) needs
no grounding: unified-planning's sequential simulator evaluates the lifted actions directly, set
up in milliseconds against the 2–5 s the grounded pddlgym task takes to build.
"""

from __future__ import annotations

import contextlib
import io
import shutil
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

# gym (pulled in by pddlgym) prints an unmaintained-package notice to stderr on import; we use only
# pddlgym's PDDL core, not gym environments, so the notice is noise for our users.
with contextlib.redirect_stderr(io.StringIO()):
    from pddlgym.core import PDDLEnv, get_successor_state
    from pddlgym.structs import Literal, State
from unified_planning.engines import CompilationKind
from unified_planning.io import PDDLWriter
from unified_planning.model import FNode
from unified_planning.plans import ActionInstance
from unified_planning.shortcuts import SequentialSimulator

from p2p_tamp.symbolic.pddl import PddlTask
from p2p_tamp.symbolic.planning import compile_problem
from p2p_tamp.symbolic.records import Fact, GroundAction, SymbolicState

_TO_STRIPS = (
    CompilationKind.QUANTIFIERS_REMOVING,
    CompilationKind.GROUNDING,
    CompilationKind.CONDITIONAL_EFFECTS_REMOVING,
    CompilationKind.DISJUNCTIVE_CONDITIONS_REMOVING,
)
_STRIPS_FEATURES = {"CONDITIONS_KIND", "EFFECTS_KIND", "TYPING", "PROBLEM_CLASS", "PROBLEM_TYPE"}
_STRIPS_CONDITIONS = {"NEGATIVE_CONDITIONS", "EQUALITIES"}


def _is_strips(task: PddlTask) -> bool:
    kind = task.problem.kind
    for feature in kind.features:
        if feature in {"ACTION_BASED", "SIMPLE_NUMERIC_PLANNING", "FLAT_TYPING"}:
            continue
        if feature in {"HIERARCHICAL_TYPING", *_STRIPS_CONDITIONS}:
            continue
        return False
    return True


class TransitionModel:
    """pddlgym-backed symbolic transition function over one problem's objects.

    States are closed-world `SymbolicState`s with the original domain's predicate names.
    Note pddlgym's convention: ground actions that repeat an object among their arguments are never
    generated (e.g. blocksworld's stack(a, a)); such actions are not reported as applicable.
    """

    def __init__(self, task: PddlTask) -> None:
        self._task = task
        self.grounded = not _is_strips(task)
        self._applicable: dict[SymbolicState, dict[GroundAction, Literal]] = {}
        self._ground_names: dict[str, GroundAction] = {}
        self._workdir: Path | None = None
        self._env: PDDLEnv | None = None
        self._simulator: SequentialSimulator | None = None
        self._fluents: tuple[tuple[FNode, Fact], ...] = ()

    @property
    def built(self) -> bool:
        """Whether the pddlgym model was made (it is on the first query)."""
        return self._env is not None

    def _build(self) -> PDDLEnv:
        """The pddlgym environment, made on first use: compiling and writing the grounded task
        takes 2-5 s, and a plan whose first skeleton the planner validated never needs it."""
        if self._env is not None:
            return self._env
        task = self._task
        if self._workdir is None:
            self._workdir = Path(tempfile.mkdtemp(prefix="p2p_pddlgym_"))
        if self.grounded:
            compiled, map_back = compile_problem(task.problem, _TO_STRIPS)
            for action in compiled.actions:
                original = map_back(ActionInstance(action, ()))
                if original is not None:
                    self._ground_names[action.name.lower()] = GroundAction(
                        original.action.name,
                        tuple(str(p) for p in original.actual_parameters),
                    )
            writer = PDDLWriter(compiled)
            domain_file = self._workdir / "domain.pddl"
            (self._workdir / "problems").mkdir()
            writer.write_domain(str(domain_file))
            writer.write_problem(str(self._workdir / "problems" / "problem.pddl"))
        else:
            domain_file = self._workdir / "domain.pddl"
            shutil.copy(task.domain_path, domain_file)
            (self._workdir / "problems").mkdir()
            (self._workdir / "problems" / "problem.pddl").write_text(task.to_pddl())
        env = PDDLEnv(
            str(domain_file),
            str(self._workdir / "problems"),
            operators_as_actions=True,
            dynamic_action_space=True,
        )
        env.fix_problem_index(0)
        initial, _ = env.reset()
        self._objects = initial.objects
        self._goal = initial.goal
        self._names = {str(o.name): o for o in initial.objects}
        self._predicates = {p.name: p for p in env.domain.predicates.values()}
        self._action_names = {p.name for p in env.action_predicates}
        # Facts of predicates the compilation removed (static ones) are carried through unchanged.
        self._initial = self._from_literals(initial.literals) | {
            f for f in task.initial_state().facts if f.predicate not in self._predicates
        }
        self._env = env
        return env

    def close(self) -> None:
        if self._simulator is not None:
            self._simulator.destroy()
            self._simulator = None
        if self._workdir is not None:
            shutil.rmtree(self._workdir, ignore_errors=True)

    def __enter__(self) -> TransitionModel:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def initial_state(self) -> SymbolicState:
        self._build()
        return SymbolicState(frozenset(self._initial))

    def replay(self, actions: Iterable[GroundAction]) -> tuple[str, SymbolicState | None]:
        """Apply `actions` in turn from the initial state: ("", the state reached), or (why the
        first inapplicable one is, None). The same states `successor` gives, without building
        the pddlgym model (unified-planning's simulator on the lifted task)."""
        actions = tuple(actions)
        why, states = self.replay_states(actions, every=False)
        return why, (states[-1] if not why else None)

    def replay_states(
        self, actions: Iterable[GroundAction], every: bool = True
    ) -> tuple[str, list[SymbolicState]]:
        """`replay`, with the state after each action (after the last only, unless `every`;
        the initial state for no action); on an inapplicable action, why and the states so
        far."""
        if self._simulator is None:
            problem = self._task.problem
            self._simulator = SequentialSimulator(problem=problem)
            # Every ground boolean fluent, to read a state back as closed-world facts.
            self._fluents = tuple(
                (exp, Fact(exp.fluent().name, tuple(str(a) for a in exp.args)))
                for exp in problem.initial_values
                if exp.fluent().type.is_bool_type()
            )
        simulator = self._simulator

        def read(state: Any) -> SymbolicState:
            return SymbolicState(
                frozenset(f for exp, f in self._fluents if state.get_value(exp).is_true())
            )

        state = simulator.get_initial_state()
        states: list[SymbolicState] = []
        for t, action in enumerate(actions):
            try:
                instance = self._task.action_instance(action)
            except ValueError as error:
                return f"step {t + 1}: {error}", states
            if not simulator.is_applicable(state, instance):
                return f"step {t + 1}: {action} is not applicable", states
            state = simulator.apply_unsafe(state, instance)
            if every:
                states.append(read(state))
        return "", states if every and states else [read(state)]

    def _from_literals(self, literals: Iterable[Literal]) -> set[Fact]:
        return {
            Fact(lit.predicate.name, tuple(str(v.name) for v in lit.variables))
            for lit in literals
            if lit.predicate.name not in self._action_names
        }

    def _to_state(self, state: SymbolicState) -> State:
        literals = set()
        for fact in state.facts:
            predicate = self._predicates.get(fact.predicate)
            if predicate is None:
                continue  # static predicate compiled away
            literals.add(predicate(*(self._names[a] for a in fact.args)))
        return State(frozenset(literals), self._objects, self._goal)

    def _to_action(self, literal: Literal) -> GroundAction:
        if self.grounded:
            return self._ground_names[literal.predicate.name.lower()]
        return GroundAction(literal.predicate.name, tuple(str(v.name) for v in literal.variables))

    def _applicable_literals(self, state: SymbolicState) -> dict[GroundAction, Literal]:
        """The applicable ground actions of `state` and their pddlgym literals (memoised). A
        grounded action with state-dependent conditional effects was compiled into one
        operator per case, with exclusive preconditions: the literal is the applicable case."""
        found = self._applicable.get(state)
        if found is None:
            literals = self._build().action_space.all_ground_literals(self._to_state(state))
            found = {self._to_action(lit): lit for lit in literals}
            self._applicable[state] = found
        return found

    def applicable(self, state: SymbolicState) -> list[GroundAction]:
        """The ground actions whose preconditions hold in `state`, sorted (memoised by state)."""
        return sorted(self._applicable_literals(state))

    def successor(self, state: SymbolicState, action: GroundAction) -> SymbolicState:
        """The state after applying `action`; ValueError if it is not applicable."""
        # Checked here, not left to pddlgym: for grounded (parameterless) operators its
        # successor function applies the effects even when object preconditions are false.
        literal = self._applicable_literals(state).get(action)
        if literal is None:
            raise ValueError(f"{action} is not applicable")
        current = self._to_state(state)
        after = get_successor_state(
            current,
            literal,
            self._build().domain,
            raise_error_on_invalid_action=False,
            inference_mode="csp",
        )
        carried = {f for f in state.facts if f.predicate not in self._predicates}
        return SymbolicState(frozenset(self._from_literals(after.literals) | carried))
