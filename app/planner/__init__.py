"""Planning with Fast Downward: text-level runs, model-level plans and partial trajectories.

run_fast_downward(domain_text, problem_text, ...)  one planner call on PDDL text
plan(domain, problem, ...)                          model objects in, partial plan fallback
PlannerResult / PlannerStatus                       every planner outcome, as a value
PlannerUnavailableError                             the planner is not installed
"""

from app.planner.fast_downward import DEFAULT_SEARCH, known_aliases, run_fast_downward
from app.planner.partial import PartialOutcome, greedy_partial
from app.planner.planning import plan
from app.planner.result import PlannerResult, PlannerStatus, PlannerUnavailableError

__all__ = [
    "DEFAULT_SEARCH",
    "PartialOutcome",
    "PlannerResult",
    "PlannerStatus",
    "PlannerUnavailableError",
    "greedy_partial",
    "known_aliases",
    "plan",
    "run_fast_downward",
]
