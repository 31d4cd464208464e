"""Behaviours: the `Task` protocol, its registry, and the paper's two tasks (phototaxis, RF-localization).

Add one: write a file with `observe` and `score` and call `register(Task(...))` (notebook 05 shows it).
"""

from mjx_khepera._src.tasks import phototaxis, rf_localization
from mjx_khepera._src.tasks.base import TASKS, Task, TaskParams, get, register, source_area, success_radius, task_of
from mjx_khepera._src.tasks.terms import StepTerms, step_terms

__all__ = [
    "TASKS",
    "StepTerms",
    "Task",
    "TaskParams",
    "get",
    "phototaxis",
    "register",
    "rf_localization",
    "source_area",
    "step_terms",
    "success_radius",
    "task_of",
]
