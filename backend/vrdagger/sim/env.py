"""The environment: one task, one embodiment, gymnasium-style `reset` / `step`.

Control runs at `control_hz` (20 Hz) over physics steps of `physics_dt` (2 ms): one `step` writes the hand joint
targets to the position actuators and the wrist target to the mocap body (see `vrdagger.sim.action`), then
advances `n_substeps` = 1 / (control_hz * physics_dt) physics steps in one `mj_step` call.

Observations (dict of numpy arrays):

* ``hand_qpos`` (n,)        actuated joint positions, action order
* ``ee_pose`` (9,)          wrist position (3) and 6D rotation (6), world frame
* ``privileged`` (k,)       the task's object state, fields `task.privileged_layout` (`task.unpack` splits it)
* ``fingertip_force`` (f,)  normal contact force on each fingertip zone (N), `embodiment.finger_names` order
* ``time`` (1,)             simulation time since reset (s)
* ``rgb_wrist``, ``rgb_external`` (H, W, 3) uint8, only for the cameras asked for

Sensor-derived values (fingertip forces, contact flags) describe the state one physics step before the
returned state, as with `mj_step`; positions and velocities are those of the returned state.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from vrdagger.sim import assembly as asm  # noqa: E402
from vrdagger.sim.action import (  # noqa: E402
    WRIST_MODES,
    ActionError,
    ActionLayout,
    WristLimits,
    wrist_target,
)
from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT  # noqa: E402
from vrdagger.sim.embodiment import EmbodimentSpec, load_embodiment  # noqa: E402
from vrdagger.sim.episode_state import reset_state, update_latches  # noqa: E402
from vrdagger.sim.observations import ee_pose9  # noqa: E402
from vrdagger.sim.rendering import offscreen_renderer  # noqa: E402
from vrdagger.sim.state import SimState  # noqa: E402
from vrdagger.sim.tasks import Task, make_task  # noqa: E402
from vrdagger.sim.tasks.base import StateView, check_difficulty  # noqa: E402

CAMERAS = ("wrist", "external")
DEFAULT_TIME_LIMIT = 8.0


class VRDaggerEnv:
    """A task with an embodiment on a mocap-driven floating wrist.

    >>> env = VRDaggerEnv("valve", "xhand_right")
    >>> obs, info = env.reset(seed=0, difficulty="default")
    >>> obs, reward, terminated, truncated, info = env.step(env.hold_action())
    """

    def __init__(
        self,
        task: str | Task = "valve",
        embodiment: str | EmbodimentSpec = DEFAULT_EMBODIMENT,
        *,
        control_hz: float = 20.0,
        physics_dt: float = 0.002,
        time_limit: float = DEFAULT_TIME_LIMIT,
        wrist_mode: str = "delta",
        cameras: Sequence[str] = (),
        image_size: tuple[int, int] = (96, 96),
        terminate_on_success: bool = True,
        max_delta_pos: float = 0.05,
        max_delta_rot: float = 0.5,
    ):
        self.task = make_task(task) if isinstance(task, str) else task
        self.embodiment = load_embodiment(embodiment) if isinstance(embodiment, str) else embodiment
        if isinstance(embodiment, str) and embodiment == self.embodiment.name:
            model = asm.compile_scene(self.task.name, embodiment)
        else:
            model = asm.build_spec(self.task, self.embodiment).compile()
        substeps = 1.0 / (control_hz * physics_dt)
        if control_hz <= 0 or physics_dt <= 0 or abs(substeps - round(substeps)) > 1e-6 or round(substeps) < 1:
            raise ValueError(f"1 / (control_hz * physics_dt) must be a positive integer, got {substeps:g}")
        if physics_dt != model.opt.timestep:
            model = _copy_model(model)
            model.opt.timestep = physics_dt
        self.model = model
        self.data = mujoco.MjData(model)
        self.index = asm.index_scene(model, self.task.name, self.embodiment)
        self.task.bind(model)
        self.n_substeps = int(round(substeps))
        self.control_dt = 1.0 / control_hz
        self.time_limit = float(time_limit)
        self.terminate_on_success = terminate_on_success
        self.layout = ActionLayout(self.embodiment.n_joints)
        self.wrist_mode = self._check_mode(wrist_mode)
        unknown = [c for c in cameras if c not in CAMERAS]
        if unknown:
            raise ValueError(f"unknown cameras {unknown}; available: {CAMERAS}")
        self.cameras = tuple(cameras)
        self.image_size = (int(image_size[0]), int(image_size[1]))
        self._renderer: Any = None
        self.wrist_limits = WristLimits(
            float(max_delta_pos),
            float(max_delta_rot),
            np.array(self.task.workspace_lo),
            np.array(self.task.workspace_hi),
        )
        self.signature = f"{self.task.name}/{self.embodiment.name}/nq{model.nq}/nv{model.nv}/nu{model.nu}"
        self._reset_done = False
        self.reset(seed=0)
        self._reset_done = False

    # ---- properties ----------------------------------------------------------------------------------------
    @property
    def action_dim(self) -> int:
        return self.layout.dim

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def success(self) -> bool:
        return bool(self.data.userdata[asm.USERDATA_SUCCESS] > 0.5)

    @property
    def subtask_success(self) -> bool:
        return bool(self.data.userdata[asm.USERDATA_SUBTASK] > 0.5)

    @property
    def step_count(self) -> int:
        return int(self.data.userdata[asm.USERDATA_STEP])

    @property
    def max_steps(self) -> int:
        return int(math.ceil(self.time_limit / self.control_dt - 1e-9))

    @staticmethod
    def _check_mode(mode: str) -> str:
        if mode not in WRIST_MODES:
            raise ValueError(f"wrist_mode must be one of {WRIST_MODES}, got {mode!r}")
        return mode

    # ---- episode -------------------------------------------------------------------------------------------
    def reset(
        self, seed: int | None = None, difficulty: str = "default", options: dict | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Sample an initial state from the task's `difficulty` distribution, reproducibly from `seed`."""
        if options and "difficulty" in options:
            difficulty = options["difficulty"]
        check_difficulty(difficulty)
        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(1)[0])
        if not isinstance(seed, int | np.integer) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        reset_state(self.model, self.data, self.index, self.task, self.embodiment, int(seed), difficulty)
        self._reset_done = True
        return self.observe(), self.info()

    def step(
        self, action: np.ndarray, wrist_mode: str | None = None
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Apply one action for one control period. Bad input raises ActionError and changes nothing."""
        mode = self.wrist_mode if wrist_mode is None else self._check_mode(wrist_mode)
        a = self.layout.validate(action)
        d, ix = self.data, self.index
        free = d.qpos[ix.free_qpos : ix.free_qpos + 7]
        pos, quat = wrist_target(a, self.layout, free[:3], free[3:7], mode, self.wrist_limits)
        d.ctrl[ix.actuators] = np.clip(a[self.layout.hand], ix.ctrl_lo, ix.ctrl_hi)
        d.mocap_pos[ix.mocap] = pos
        d.mocap_quat[ix.mocap] = quat
        mujoco.mj_step(self.model, d, self.n_substeps)
        d.userdata[asm.USERDATA_STEP] += 1
        sv = StateView.of(d)
        success = self.task.success(sv)
        update_latches(sv.userdata, success, self.task.subtask(sv), sv.time)
        terminated = self.terminate_on_success and self.success
        truncated = (not terminated) and self.step_count >= self.max_steps
        return self.observe(), float(success[0]), bool(terminated), bool(truncated), self.info()

    def info(self) -> dict[str, Any]:
        """The episode so far: success, subtask, their times, sim time, step, seed, difficulty (as step() returns)."""
        u = self.data.userdata
        return {
            "success": self.success,
            "subtask_success": self.subtask_success,
            "completion_time": float(u[asm.USERDATA_SUCCESS_TIME]) if self.success else None,
            "subtask_time": float(u[asm.USERDATA_SUBTASK_TIME]) if self.subtask_success else None,
            "time": self.time,
            "step": self.step_count,
            "seed": int(u[asm.USERDATA_SEED]),
            "difficulty": "hard" if u[asm.USERDATA_DIFFICULTY] > 0.5 else "default",
        }

    # ---- observations --------------------------------------------------------------------------------------
    def observe(self) -> dict[str, np.ndarray]:
        d, ix = self.data, self.index
        obs = {
            "hand_qpos": d.qpos[ix.hand_qpos],
            "ee_pose": ee_pose9(d.qpos[ix.free_qpos : ix.free_qpos + 7]),
            "privileged": self.task.privileged(StateView.of(d))[0],
            "fingertip_force": d.sensordata[ix.touch_adr],
            "time": np.array([d.time]),
        }
        for cam in self.cameras:
            obs[f"rgb_{cam}"] = self.render(cam)
        return obs

    def render(self, camera: str = "external", size: tuple[int, int] | None = None) -> np.ndarray:
        """(H, W, 3) uint8 from the wrist or the external camera (one offscreen renderer per env)."""
        if camera not in CAMERAS:
            raise ValueError(f"unknown camera {camera!r}; available: {CAMERAS}")
        size = size or self.image_size
        if self._renderer is None or (self._renderer.height, self._renderer.width) != size:
            if self._renderer is not None:
                self._renderer.close()
            self._renderer = offscreen_renderer(self.model, size)
        cam_id = self.index.wrist_camera if camera == "wrist" else self.index.external_camera
        self._renderer.update_scene(self.data, camera=cam_id)
        return self._renderer.render()

    def body_poses(self) -> np.ndarray:
        """(nbody, 7) float32 world position and quaternion (w, x, y, z) of every body, id order."""
        return np.concatenate([self.data.xpos, self.data.xquat], axis=1).astype(np.float32)

    # ---- state ---------------------------------------------------------------------------------------------
    def get_state(self) -> SimState:
        return SimState.capture(self.model, self.data, self.signature)

    def set_state(self, state: SimState) -> None:
        state.restore(self.model, self.data, self.signature)
        self._reset_done = True

    # ---- helpers -------------------------------------------------------------------------------------------
    def ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured wrist (end-effector) position and quaternion, world frame."""
        free = self.data.qpos[self.index.free_qpos : self.index.free_qpos + 7]
        return free[:3].copy(), free[3:7].copy()

    def hold_action(self) -> np.ndarray:
        """Keep the wrist where it is and the joints at their current targets (delta mode)."""
        return self.layout.pack(self.data.ctrl[self.index.actuators], np.zeros(3), np.eye(3))

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _copy_model(model: mujoco.MjModel) -> mujoco.MjModel:
    import copy

    return copy.copy(model)


__all__ = ["ActionError", "VRDaggerEnv"]
