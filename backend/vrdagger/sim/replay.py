"""Replay recorded simulator states into a task's model: the body poses of every state (desktop playback, the
3D replay of a review snippet) or a camera's frames (the review video).

    track = replay_body_poses("valve", states, "xhand_right")   # states: (T, state size) mjSTATE_INTEGRATION
    track.bodies, track.times, track.poses                       # poses: (T, nbody, 7) px py pz qw qx qy qz
    frames = replay_frames("valve", states, "external", (240, 320))   # (T, 240, 320, 3) uint8
    progress = replay_progress("valve", states)                      # (T,) the task's progress in [0, 1]

States that do not fit the scene (another model, NaN) raise `StateError` naming what is wrong.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from vrdagger.sim.assembly import HAND_PREFIX
from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT
from vrdagger.sim.env import VRDaggerEnv
from vrdagger.sim.glb_export import body_names
from vrdagger.sim.state import SimState, StateError, state_size
from vrdagger.sim.tasks.base import StateView


@dataclass(frozen=True)
class BodyPoseTrack:
    bodies: list[str]  # id order, as in the scene's GLB
    times: np.ndarray  # (T,) simulated seconds of each state
    poses: np.ndarray  # (T, nbody, 7) float32 world position and quaternion (w, x, y, z)


def _replay(
    task: str,
    states: np.ndarray,
    embodiment: str,
    read: Callable[[VRDaggerEnv], np.ndarray | float],
    allocate: Callable[[VRDaggerEnv, int], np.ndarray],
) -> tuple[np.ndarray, list[str]]:
    """Restore each state in turn (exactly, `SimState`) and write `read(env)` into row i of `allocate(env, T)`;
    also the scene's body names."""
    env = VRDaggerEnv(task, embodiment)
    try:
        states = np.asarray(states, dtype=np.float64)
        if states.ndim != 2 or states.shape[1] != state_size(env.model):
            raise StateError(
                f"states have shape {states.shape}, the {task} scene with {embodiment} needs "
                f"(T, {state_size(env.model)})"
            )
        out = allocate(env, len(states))
        for i, vector in enumerate(states):
            env.set_state(SimState(vector, env.signature))
            out[i] = read(env)
        return out, body_names(env.model)
    finally:
        env.close()


def replay_body_poses(task: str, states: np.ndarray, embodiment: str = DEFAULT_EMBODIMENT) -> BodyPoseTrack:
    """Every body's world pose at each state."""
    poses, bodies = _replay(
        task, states, embodiment, VRDaggerEnv.body_poses, lambda env, n: np.empty((n, env.model.nbody, 7), np.float32)
    )
    # the state vector starts with the simulated time (mjSTATE_TIME is its first component)
    return BodyPoseTrack(bodies, np.asarray(states, dtype=np.float64)[:, 0].copy(), poses)


def replay_frames(
    task: str,
    states: np.ndarray,
    camera: str = "external",
    size: tuple[int, int] = (240, 320),
    embodiment: str = DEFAULT_EMBODIMENT,
) -> np.ndarray:
    """(T, H, W, 3) uint8: `camera` ("external" or "wrist") rendered at each restored state, `size` = (H, W)."""
    frames, _ = _replay(
        task, states, embodiment, lambda env: env.render(camera, size), lambda _, n: np.empty((n, *size, 3), np.uint8)
    )
    return frames


APPROACH_WEIGHT = 0.3  # the share of progress a person credits to reaching the object before the task moves


def _progress_and_reach(env: VRDaggerEnv) -> np.ndarray:
    view = StateView.of(env.data)
    palm = env.data.site(f"{HAND_PREFIX}palm_center").xpos
    target = env.data.body(env.task.approach_body(view)).xpos
    return np.array([env.task.progress(view)[0], np.linalg.norm(palm - target)])


def replay_progress(task: str, states: np.ndarray, embodiment: str = DEFAULT_EMBODIMENT) -> np.ndarray:
    """(T,) how far towards the goal the episode is at each restored state, as a person watching judges it:
    `APPROACH_WEIGHT` for the palm closing on the object (its distance against the first state's), the rest the
    task's own measure (`Task.progress`); once the task's measure moves, the reach counts as done."""
    rows, _ = _replay(task, states, embodiment, _progress_and_reach, lambda _, n: np.empty((n, 2)))
    measure, distance = rows[:, 0], rows[:, 1]
    reached = np.clip(1.0 - distance / max(distance[0], 1e-6), 0.0, 1.0)
    reached = np.where(np.maximum.accumulate(measure) > 0, 1.0, reached)
    return APPROACH_WEIGHT * reached + (1.0 - APPROACH_WEIGHT) * measure
