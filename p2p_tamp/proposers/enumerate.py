"""The enumerate proposer: the paper's search fallback. Every precondition-valid primitive
sequence up to the depth: first every sequence whose symbolic effects reach the goal, shortest
first across depths, then the others, shortest first, because the detected state may be wrong
and the model, not the symbolic goal test, has the last word.

The goal-reaching ones are found by a search over symbolic states, not by listing every
sequence: a breadth-first search from the detected state (each state once) gives every state's
distance to the nearest goal state, and the sequences of each depth are then walked only through
states from which the goal is still reachable in the steps left.

Pruning (counted by `count_sequences`): a sequence is dropped when it revisits a symbolic state
it has already been in (a primitive that undoes itself, e.g. picking a cup from the table and
placing it back on the table, or a loop of such steps). Geometry can differ between such
sequences, but the optimiser chooses positions within each step anyway.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from p2p_tamp.proposers.base import Proposal, Proposer, register_proposer
from p2p_tamp.symbolic.bindings import Bindings
from p2p_tamp.symbolic.pddl import PddlTask
from p2p_tamp.symbolic.records import Fact, GroundAction, Skeleton, SymbolicState
from p2p_tamp.symbolic.successors import TransitionModel

_HAND_EMPTY = Fact("hand-empty")


class _Graph:
    """Successors memoised by state: the same states recur on many paths."""

    def __init__(
        self, transitions: TransitionModel, check: Callable[[], object] = lambda: None
    ) -> None:
        self.transitions = transitions
        self._check = check  # raises when the search must stop (its share of the time spent)
        self._edges: dict[SymbolicState, list[tuple[GroundAction, SymbolicState]]] = {}

    def edges(self, state: SymbolicState) -> list[tuple[GroundAction, SymbolicState]]:
        found = self._edges.get(state)
        if found is None:
            self._check()
            found = [
                (a, self.transitions.successor(state, a))
                for a in self.transitions.applicable(state)
            ]
            self._edges[state] = found
        return found


def _complete(state: SymbolicState, start: SymbolicState) -> bool:
    """A sequence ends after a whole primitive: the hand is as empty as it was at the start."""
    return state.holds(_HAND_EMPTY) or not start.holds(_HAND_EMPTY)


def _paths(
    graph: _Graph,
    start: SymbolicState,
    depth: int,
    prune: bool,
    to_goal: dict[SymbolicState, int] | None = None,
) -> Iterator[tuple[tuple[GroundAction, ...], SymbolicState]]:
    """Every sequence of exactly `depth` actions from `start` (depth-first, sorted actions);
    with `to_goal` (state → steps to the nearest goal state), only those through states whose
    goal is within the steps left."""
    stack: list[tuple[SymbolicState, tuple[GroundAction, ...], frozenset[SymbolicState]]] = [
        (start, (), frozenset({start}))
    ]
    while stack:
        state, path, visited = stack.pop()
        if len(path) == depth:
            yield path, state
            continue
        left = depth - len(path) - 1
        for action, after in reversed(graph.edges(state)):
            if prune and after in visited:
                continue
            if to_goal is not None and to_goal.get(after, depth + 1) > left:
                continue
            stack.append((after, (*path, action), visited | {after}))


def goal_distances(
    graph: _Graph, start: SymbolicState, depth: int, is_goal: Callable[[SymbolicState], bool]
) -> dict[SymbolicState, int]:
    """Steps from each state within `depth` of `start` to the nearest state where `is_goal`
    holds (states that reach none are left out): a breadth-first search forwards, then one
    backwards from the goal states over the edges it found."""
    seen, frontier = {start}, [start]
    parents: dict[SymbolicState, set[SymbolicState]] = {}
    for _ in range(depth):
        following = []
        for state in frontier:
            for _, after in graph.edges(state):
                parents.setdefault(after, set()).add(state)
                if after not in seen:
                    seen.add(after)
                    following.append(after)
        frontier = following
    distance = {s: 0 for s in seen if is_goal(s)}
    layer = list(distance)
    while layer:
        following = []
        for state in layer:
            for parent in parents.get(state, ()):
                if parent not in distance:
                    distance[parent] = distance[state] + 1
                    following.append(parent)
        layer = following
    return distance


@register_proposer("enumerate")
class EnumerateProposer(Proposer):
    def _propose(
        self, task: PddlTask, bindings: Bindings, transitions: TransitionModel
    ) -> Iterator[Proposal]:
        graph = _Graph(transitions, lambda: self.config.left(1.0))
        start = transitions.initial_state()
        goal = task.goal()

        def reached(state: SymbolicState) -> bool:
            return _complete(state, start) and goal.satisfied_by(state)

        depths = range(1, self.config.depth + 1)
        to_goal = goal_distances(graph, start, self.config.depth, reached)
        for depth in depths:
            for path, end in _paths(graph, start, depth, prune=True, to_goal=to_goal):
                if reached(end):
                    yield Proposal(Skeleton(path), self.name, f"depth {depth}, reaches the goal")
        for depth in depths:
            for path, end in _paths(graph, start, depth, prune=True):
                if _complete(end, start) and not reached(end):
                    yield Proposal(Skeleton(path), self.name, f"depth {depth}")


@dataclass(frozen=True)
class SequenceCount:
    """Complete primitive sequences of `depth` actions: all precondition-valid ones, those left
    after pruning, and how many of those reach the symbolic goal."""

    depth: int
    unpruned: int
    pruned: int
    reaching_goal: int


def count_sequences(
    task: PddlTask, transitions: TransitionModel, depth: int
) -> list[SequenceCount]:
    """What enumeration to `depth` costs with and without pruning (counts per depth)."""
    graph = _Graph(transitions)
    start = transitions.initial_state()
    goal = task.goal()
    out = []
    for d in range(1, depth + 1):
        unpruned = sum(_complete(end, start) for _, end in _paths(graph, start, d, prune=False))
        kept = [end for _, end in _paths(graph, start, d, prune=True) if _complete(end, start)]
        out.append(SequenceCount(d, unpruned, len(kept), sum(goal.satisfied_by(e) for e in kept)))
    return out
