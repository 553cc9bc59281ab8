"""General multi-objective evolutionary engine (knows nothing of robots).

Problems follow the batch protocol of :mod:`evolution.problem`
(``n_var, n_obj, n_constr, xl, xu``, ``evaluate(X) -> (F, G)``, minimisation,
``G <= 0`` feasible, optional ``maximize`` flags). Run one with
``minimize(problem, NSGA2())`` or ``minimize(problem, MODE())``::

    from evolution import NSGA2, minimize, hypervolume
    from evolution.testproblems import ZDT

    res = minimize(ZDT(1), NSGA2(), n_eval=25000, seed=1)
    res.F                       # feasible first front, problem's sign convention
    pick = res.fuzzy_pick()     # eq. (29); pick.index into res.X / res.F
    hypervolume(res.F, ref=[1.1, 1.1])

Ranks are 0-based throughout (rank 0 = the paper's "rank 1").
"""

from .crowding import crowding_distance
from .decision import FuzzyPick, fuzzy_pick, mean_membership, membership
from .loop import minimize
from .metrics import (algorithm_effort, algorithm_effort_fixed_time, hypervolume, igd,
                      normalization_bounds, optimiser_overhead, rni, ssm)
from .mode import MODE
from .names import ALGORITHMS
from .nsga2 import NSGA2
from .problem import ProblemInfo, check_problem
from .result import GenerationInfo, HistoryEntry, Result
from .sorting import (constrained_dominates, constrained_rank, constraint_violation,
                      dominance_matrix, nondominated_rank)
from .stagnation import HVStagnation
from .state import State

# the class of each algorithm of ALGORITHMS (their names are the classes' ``name``)
ALGORITHM_CLASSES = {cls.name: cls for cls in (NSGA2, MODE)}

__all__ = [
    "ALGORITHMS", "ALGORITHM_CLASSES", "minimize", "NSGA2", "MODE", "Result", "GenerationInfo", "HistoryEntry", "State",
    "HVStagnation",
    "fuzzy_pick", "FuzzyPick", "membership", "mean_membership",
    "ssm", "rni", "optimiser_overhead", "algorithm_effort", "algorithm_effort_fixed_time",
    "hypervolume", "igd", "normalization_bounds",
    "nondominated_rank", "constrained_rank", "constraint_violation", "dominance_matrix",
    "constrained_dominates", "crowding_distance", "check_problem", "ProblemInfo",
]
