"""The enumerate proposer: the paper's search fallback. Every precondition-valid primitive
sequence up to the depth, shortest first, from pddlgym's successor states; at each depth the
sequences whose symbolic effects reach the goal come first, then the others, because the
detected state may be wrong: the model, not the symbolic goal test, has the last word.

Pruning (counted by `count_sequences`): a sequence is dropped when it revisits a symbolic state
it has already been in (a primitive that undoes itself, e.g. picking a cup from the table and
placing it back on the table, or a loop of such steps). Geometry can differ between such
sequences, but the optimiser chooses positions within each step anyway.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from p2p_tamp.proposers.base import Proposal, Proposer, register_proposer
from p2p_tamp.symbolic.bindings import Bindings
from p2p_tamp.symbolic.pddl import PddlTask
from p2p_tamp.symbolic.records import Fact, GroundAction, Skeleton, SymbolicState
from p2p_tamp.symbolic.successors import TransitionModel

_HAND_EMPTY = Fact("hand-empty")


class _Graph:
    """Successors memoised by state: the same states recur on many paths."""

    def __init__(self, transitions: TransitionModel) -> None:
        self.transitions = transitions
        self._edges: dict[SymbolicState, list[tuple[GroundAction, SymbolicState]]] = {}

    def edges(self, state: SymbolicState) -> list[tuple[GroundAction, SymbolicState]]:
        found = self._edges.get(state)
        if found is None:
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
    graph: _Graph, start: SymbolicState, depth: int, prune: bool
) -> Iterator[tuple[tuple[GroundAction, ...], SymbolicState]]:
    """Every sequence of exactly `depth` actions from `start` (depth-first, sorted actions)."""
    stack: list[tuple[SymbolicState, tuple[GroundAction, ...], frozenset[SymbolicState]]] = [
        (start, (), frozenset({start}))
    ]
    while stack:
        state, path, visited = stack.pop()
        if len(path) == depth:
            yield path, state
            continue
        for action, after in reversed(graph.edges(state)):
            if prune and after in visited:
                continue
            stack.append((after, (*path, action), visited | {after}))


@register_proposer("enumerate")
class EnumerateProposer(Proposer):
    def _propose(
        self, task: PddlTask, bindings: Bindings, transitions: TransitionModel
    ) -> Iterator[Proposal]:
        graph = _Graph(transitions)
        start = transitions.initial_state()
        goal = task.goal()
        for depth in range(1, self.config.depth + 1):
            for reaching in (True, False):
                for path, end in _paths(graph, start, depth, prune=True):
                    if _complete(end, start) and goal.satisfied_by(end) == reaching:
                        note = f"depth {depth}" + (", reaches the goal" if reaching else "")
                        yield Proposal(Skeleton(path), self.name, note)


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
