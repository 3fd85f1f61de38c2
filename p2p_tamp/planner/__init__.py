"""The planner: detected facts → proposers → optimiser → plan, and execution in simulation.

Names are imported on first use (PEP 562): `p2p_tamp.planner.methods`, which every `p2p` command
that takes `--method` reads, must not pull in torch and PyBullet with it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: exported name → the submodule that defines it
_EXPORTS = {
    "ExecutionResult": "records",
    "Method": "methods",
    "PlanResult": "records",
    "PlanStatus": "records",
    "PlanStep": "records",
    "Planner": "plan",
    "PlannerConfig": "plan",
    "PlanningProblem": "problem",
    "execute": "execution",
    "get_method": "methods",
    "load_planning_problem": "problem",
    "method_names": "methods",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


if TYPE_CHECKING:  # for type checkers; "X as X" marks a re-export
    from p2p_tamp.planner.execution import execute as execute
    from p2p_tamp.planner.methods import Method as Method
    from p2p_tamp.planner.methods import get_method as get_method
    from p2p_tamp.planner.methods import method_names as method_names
    from p2p_tamp.planner.plan import Planner as Planner
    from p2p_tamp.planner.plan import PlannerConfig as PlannerConfig
    from p2p_tamp.planner.problem import PlanningProblem as PlanningProblem
    from p2p_tamp.planner.problem import load_planning_problem as load_planning_problem
    from p2p_tamp.planner.records import ExecutionResult as ExecutionResult
    from p2p_tamp.planner.records import PlanResult as PlanResult
    from p2p_tamp.planner.records import PlanStatus as PlanStatus
    from p2p_tamp.planner.records import PlanStep as PlanStep
