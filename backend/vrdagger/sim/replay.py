"""Replay recorded simulator states into a task's model: the body poses of every state (desktop playback, the
3D replay of a review snippet) or a camera's frames (the review video).

    track = replay_body_poses("valve", states, "xhand_right")   # states: (T, state size) mjSTATE_INTEGRATION
    track.bodies, track.times, track.poses                       # poses: (T, nbody, 7) px py pz qw qx qy qz
    frames = replay_frames("valve", states, "external", (240, 320))   # (T, 240, 320, 3) uint8

States that do not fit the scene (another model, NaN) raise `StateError` naming what is wrong.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vrdagger.sim.env import VRDaggerEnv
from vrdagger.sim.glb_export import body_names
from vrdagger.sim.state import SimState, StateError, state_size


@dataclass(frozen=True)
class BodyPoseTrack:
    bodies: list[str]  # id order, as in the scene's GLB
    times: np.ndarray  # (T,) simulated seconds of each state
    poses: np.ndarray  # (T, nbody, 7) float32 world position and quaternion (w, x, y, z)


def _checked(env: VRDaggerEnv, states: np.ndarray, task: str, embodiment: str) -> np.ndarray:
    states = np.asarray(states, dtype=np.float64)
    if states.ndim != 2 or states.shape[1] != state_size(env.model):
        raise StateError(
            f"states have shape {states.shape}, the {task} scene with {embodiment} needs (T, {state_size(env.model)})"
        )
    return states


def replay_body_poses(task: str, states: np.ndarray, embodiment: str = "xhand_right") -> BodyPoseTrack:
    """Restore each state in turn (exactly, `SimState.restore`) and read every body's world pose."""
    env = VRDaggerEnv(task, embodiment)
    try:
        states = _checked(env, states, task, embodiment)
        poses = np.empty((len(states), env.model.nbody, 7), np.float32)
        for i, vector in enumerate(states):
            env.set_state(SimState(vector, env.signature))
            poses[i] = env.body_poses()
        # the state vector starts with the simulated time (mjSTATE_TIME is its first component)
        return BodyPoseTrack(body_names(env.model), states[:, 0].copy(), poses)
    finally:
        env.close()


def replay_frames(
    task: str,
    states: np.ndarray,
    camera: str = "external",
    size: tuple[int, int] = (240, 320),
    embodiment: str = "xhand_right",
) -> np.ndarray:
    """(T, H, W, 3) uint8: `camera` ("external" or "wrist") rendered at each restored state, `size` = (H, W)."""
    env = VRDaggerEnv(task, embodiment)
    try:
        states = _checked(env, states, task, embodiment)
        frames = np.empty((len(states), *size, 3), np.uint8)
        for i, vector in enumerate(states):
            env.set_state(SimState(vector, env.signature))
            frames[i] = env.render(camera, size)
        return frames
    finally:
        env.close()
