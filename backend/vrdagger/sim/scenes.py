"""Registry of scenes the server can compile, stream and export, by id.

A scene builder returns a compiled MjModel; an optional motion gives the scene something to do when no
operator or policy drives it (the demo tabletop's stream).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Protocol

import mujoco

from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT
from vrdagger.sim.demo_tabletop import DemoTabletopMotion, build_demo_tabletop


class SceneMotion(Protocol):
    """What moves a scene that no operator drives: `apply` sets its mocap bodies and controls before each physics
    step."""

    def apply(self, data: mujoco.MjData) -> None: ...


@dataclass(frozen=True)
class SceneEntry:
    id: str
    name: str
    build: Callable[[], mujoco.MjModel]
    motion: Callable[[mujoco.MjModel], SceneMotion] | None = None
    task: str | None = None  # the task this scene poses, if any
    embodiment: str | None = None


SCENES: dict[str, SceneEntry] = {
    "tabletop": SceneEntry(
        "tabletop",
        "Demo tabletop: a hand circles over a table and a cube (no task)",
        build_demo_tabletop,
        DemoTabletopMotion,
    ),
}


# ---- TASK_SCENES: the simulation package registers its task scenes here ----------------------------------
# (kept as a block of its own so that task modules are added without touching the registry's logic)
def _task_scene(task: str, embodiment: str = DEFAULT_EMBODIMENT) -> Callable[[], mujoco.MjModel]:
    def build() -> mujoco.MjModel:
        from vrdagger.sim.assembly import compile_scene

        return compile_scene(task, embodiment)

    return build


TASK_SCENES: dict[str, SceneEntry] = {
    "pan": SceneEntry(
        "pan",
        "Pan: grasp the pan, place it on the marked burner (XHand)",
        _task_scene("pan"),
        task="pan",
        embodiment=DEFAULT_EMBODIMENT,
    ),
    "drawer": SceneEntry(
        "drawer",
        "Drawer: pull open the marked drawer (XHand)",
        _task_scene("drawer"),
        task="drawer",
        embodiment=DEFAULT_EMBODIMENT,
    ),
    "valve": SceneEntry(
        "valve",
        "Valve: turn the wall valve a quarter turn (XHand)",
        _task_scene("valve"),
        task="valve",
        embodiment=DEFAULT_EMBODIMENT,
    ),
    "valve-gripper": SceneEntry(
        "valve-gripper",
        "Valve with the parallel-jaw gripper",
        _task_scene("valve", "parallel_gripper"),
        task="valve",
        embodiment="parallel_gripper",
    ),
}
# ---- end TASK_SCENES ---------------------------------------------------------------------------------------


class UnknownScene(KeyError):
    def __init__(self, scene_id: str):
        super().__init__(scene_id)
        self.scene_id = scene_id

    def __str__(self) -> str:
        known = ", ".join(sorted(all_scenes()))
        return f"unknown scene {self.scene_id!r}; known scenes: {known}"


def all_scenes() -> dict[str, SceneEntry]:
    return {**SCENES, **TASK_SCENES}


def get_scene(scene_id: str) -> SceneEntry:
    try:
        return all_scenes()[scene_id]
    except KeyError:
        raise UnknownScene(scene_id) from None


@lru_cache(maxsize=32)
def compiled_model(scene_id: str) -> mujoco.MjModel:
    """Compile once per process; MjModel is read-only after compilation, MjData is per session."""
    return get_scene(scene_id).build()
