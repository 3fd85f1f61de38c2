"""The planner: detected facts → proposers → optimiser → plan, and execution in simulation."""

from p2p_tamp.planner.execute import execute
from p2p_tamp.planner.methods import Method, get_method, method_names
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.problem import PlanningProblem, load_planning_problem
from p2p_tamp.planner.records import ExecutionResult, PlanResult, PlanStatus, PlanStep

__all__ = [
    "ExecutionResult",
    "Method",
    "PlanResult",
    "PlanStatus",
    "PlanStep",
    "Planner",
    "PlannerConfig",
    "PlanningProblem",
    "execute",
    "get_method",
    "load_planning_problem",
    "method_names",
]
