"""Task registry: `make_task("valve" | "drawer" | "pan")`."""

from __future__ import annotations

from vrdagger.sim.tasks.base import DIFFICULTIES, StateView, Task
from vrdagger.sim.tasks.drawer import DrawerTask
from vrdagger.sim.tasks.pan import PanTask
from vrdagger.sim.tasks.ranges import apply_overlay
from vrdagger.sim.tasks.valve import ValveTask

TASKS: dict[str, type[Task]] = {"valve": ValveTask, "drawer": DrawerTask, "pan": PanTask}


def make_task(name: str) -> Task:
    """The task `name`, its initial-state ranges scaled by the overlay `VRDAGGER_TASK_RANGES` names (if any)."""
    try:
        task = TASKS[name]()
    except KeyError:
        raise ValueError(f"unknown task {name!r}; known tasks: {', '.join(sorted(TASKS))}") from None
    return apply_overlay(task)


__all__ = ["DIFFICULTIES", "TASKS", "StateView", "Task", "make_task"]
