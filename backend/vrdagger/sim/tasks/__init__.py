"""Task registry: `make_task("valve" | "drawer" | "pan")`."""

from __future__ import annotations

from vrdagger.sim.tasks.base import DIFFICULTIES, StateView, Task
from vrdagger.sim.tasks.valve import ValveTask

TASKS: dict[str, type[Task]] = {"valve": ValveTask}

try:  # the other tasks register themselves when their modules exist
    from vrdagger.sim.tasks.drawer import DrawerTask

    TASKS["drawer"] = DrawerTask
except ImportError:  # pragma: no cover
    pass
try:
    from vrdagger.sim.tasks.pan import PanTask

    TASKS["pan"] = PanTask
except ImportError:  # pragma: no cover
    pass


def make_task(name: str) -> Task:
    try:
        return TASKS[name]()
    except KeyError:
        raise ValueError(f"unknown task {name!r}; known tasks: {', '.join(sorted(TASKS))}") from None


__all__ = ["DIFFICULTIES", "TASKS", "StateView", "Task", "make_task"]
