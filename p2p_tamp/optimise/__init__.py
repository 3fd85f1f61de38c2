"""Continuous-parameter optimisation of a skeleton over the RD model (CEM), and the baselines'
parameter choosers."""

from p2p_tamp.optimise.cem import CemConfig, OptimiseResult, OptimiseStatus, optimise
from p2p_tamp.optimise.problem import OptimisationProblem, StepSpec, build_problem

__all__ = [
    "CemConfig",
    "OptimisationProblem",
    "OptimiseResult",
    "OptimiseStatus",
    "StepSpec",
    "build_problem",
    "optimise",
]
