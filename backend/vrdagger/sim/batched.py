"""Batched rollouts: N simulations of one task+embodiment stepped by `mujoco.batch` on a thread pool.

`mujoco.batch.Batch` keeps each simulation's mjSTATE_INTEGRATION row and steps them on `nthread` threads with the
GIL released; its results are bit-identical to a loop over one MjData per simulation at any thread count, so a
batched rollout reproduces the single environment exactly (same seed, same actions -> same states). The action
interface, observations and success bookkeeping are `VRDaggerEnv`'s, vectorised over the leading dimension:
one policy call per control step serves every environment.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import mujoco.batch
import numpy as np

from vrdagger.sim import assembly as asm
from vrdagger.sim.action import wrist_target
from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT
from vrdagger.sim.env import VRDaggerEnv
from vrdagger.sim.episode_state import reset_state, update_latches
from vrdagger.sim.observations import observe_batch
from vrdagger.sim.state import STATE_SPEC, SimState, StateError
from vrdagger.sim.tasks.base import StateView, check_difficulty

Policy = Callable[[dict[str, np.ndarray]], np.ndarray]


class BatchedEnv:
    """`num_envs` copies of `VRDaggerEnv(task, embodiment, **kwargs)` (cameras are not batched)."""

    def __init__(
        self,
        task: str = "valve",
        embodiment: str = DEFAULT_EMBODIMENT,
        num_envs: int = 64,
        nthread: int = 0,
        **env_kwargs,
    ):
        if num_envs < 1:
            raise ValueError("num_envs must be >= 1")
        env_kwargs.pop("cameras", None)
        self.template = VRDaggerEnv(task, embodiment, **env_kwargs)
        t = self.template
        self.task, self.embodiment, self.index, self.layout = t.task, t.embodiment, t.index, t.layout
        self.model = t.model
        self.control_dt, self.n_substeps, self.max_steps = t.control_dt, t.n_substeps, t.max_steps
        self.num_envs = num_envs
        self.batch = mujoco.batch.Batch(self.model, nsim=num_envs, nthread=nthread)
        self._scratch = mujoco.MjData(self.model)
        b = self.batch
        self.qpos, self.qvel, self.ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self.mocap_pos, self.mocap_quat = b.bind("mocap_pos"), b.bind("mocap_quat")
        self.userdata, self.time = b.bind("userdata"), b.bind("time")
        self.sensordata = b.bind("sensordata")
        self.done = np.zeros(num_envs, dtype=bool)

    @property
    def nthread(self) -> int:
        return self.batch.nthread

    def _view(self) -> StateView:
        return StateView(
            self.qpos, self.qvel, self.mocap_pos, self.mocap_quat, self.userdata, self.sensordata, self.time.reshape(-1)
        )

    def observe(self) -> dict[str, np.ndarray]:
        return observe_batch(self.index, self.task, self._view())

    # ---- episodes ------------------------------------------------------------------------------------------
    def reset(self, seeds: Sequence[int], difficulty: str = "default") -> dict[str, np.ndarray]:
        """Reset every simulation i to episode (seeds[i], difficulty), exactly as `VRDaggerEnv.reset` does."""
        check_difficulty(difficulty)
        if len(seeds) != self.num_envs:
            raise ValueError(f"need {self.num_envs} seeds, got {len(seeds)}")
        vec = np.empty(self.batch.nstate)
        for i, seed in enumerate(seeds):
            reset_state(self.model, self._scratch, self.index, self.task, self.embodiment, int(seed), difficulty)
            mujoco.mj_getState(self.model, self._scratch, vec, STATE_SPEC)
            self.batch.state[i] = vec
        self.batch.forward()
        self.done[:] = False
        return self.observe()

    def step(
        self, actions: np.ndarray, wrist_mode: str = "delta"
    ) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Step every simulation that is not done; done ones keep their final state. Returns arrays (N, ...)."""
        a = self.layout.validate(actions, batch=self.num_envs)
        ix = self.index
        active = np.flatnonzero(~self.done)
        if active.size:
            free = self.qpos[active, ix.free_qpos : ix.free_qpos + 7]
            t = self.template
            # the single env's scalar routine, row by row: bit-identical wrist targets to VRDaggerEnv.step
            targets = [
                wrist_target(a[i], self.layout, free[k, :3], free[k, 3:7], wrist_mode, t.wrist_limits)
                for k, i in enumerate(active)
            ]
            pos = np.array([p for p, _ in targets])
            quat = np.array([q for _, q in targets])
            ctrl = self.ctrl[active]
            ctrl[:, ix.actuators] = np.clip(a[active][:, self.layout.hand], ix.ctrl_lo, ix.ctrl_hi)
            self.ctrl[active] = ctrl
            mp, mq = self.mocap_pos[active], self.mocap_quat[active]
            mp[:, ix.mocap], mq[:, ix.mocap] = pos, quat
            self.mocap_pos[active], self.mocap_quat[active] = mp, mq
            self.batch.step(ids=active, nstep=self.n_substeps)
            ud = self.userdata[active]
            ud[:, asm.USERDATA_STEP] += 1
            self.userdata[active] = ud
        s = self._view()
        success = self.task.success(s)
        ud = self.userdata[active]
        sub = StateView(
            s.qpos[active],
            s.qvel[active],
            s.mocap_pos[active],
            s.mocap_quat[active],
            ud,
            s.sensordata[active],
            s.time[active],
        )
        update_latches(ud, success[active], self.task.subtask(sub), sub.time)
        self.userdata[active] = ud
        succeeded = self.userdata[:, asm.USERDATA_SUCCESS] > 0.5
        terminated = succeeded if self.template.terminate_on_success else np.zeros(self.num_envs, dtype=bool)
        truncated = ~terminated & (self.userdata[:, asm.USERDATA_STEP] >= self.max_steps)
        self.done |= terminated | truncated
        return self.observe(), success.astype(float), terminated, truncated, self.info()

    def info(self) -> dict[str, np.ndarray]:
        u = self.userdata
        return {
            "success": u[:, asm.USERDATA_SUCCESS] > 0.5,
            "subtask_success": u[:, asm.USERDATA_SUBTASK] > 0.5,
            "completion_time": np.where(u[:, asm.USERDATA_SUCCESS] > 0.5, u[:, asm.USERDATA_SUCCESS_TIME], np.nan),
            "step": u[:, asm.USERDATA_STEP].astype(int),
            "time": self.time.reshape(-1).copy(),
        }

    # ---- state ---------------------------------------------------------------------------------------------
    def get_state(self, i: int) -> SimState:
        return SimState(np.array(self.batch.state[i]), self.template.signature)

    def set_state(self, i: int, state: SimState) -> None:
        if state.signature != self.template.signature:
            raise StateError(f"state was captured in {state.signature!r}, not {self.template.signature!r}")
        self.batch.state[i] = state.vector
        self.batch.forward(ids=[i])
        self.done[i] = False


@dataclass
class RolloutResult:
    seeds: np.ndarray
    success: np.ndarray  # (N,) bool
    subtask_success: np.ndarray
    completion_time: np.ndarray  # (N,) s, NaN where not successful
    steps: np.ndarray
    env_steps: int  # control steps taken in total
    wall_time: float

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.success))

    @property
    def subtask_rate(self) -> float:
        return float(np.mean(self.subtask_success))


def rollout(
    env: BatchedEnv, policy: Policy, seeds: Sequence[int], difficulty: str = "default", max_steps: int | None = None
) -> RolloutResult:
    """Run one episode per simulation with one batched `policy(obs) -> actions (N, A)` call per control step."""
    import time

    t0 = time.perf_counter()
    obs = env.reset(seeds, difficulty)
    steps = 0
    for _ in range(max_steps or env.max_steps):
        if env.done.all():
            break
        steps += int((~env.done).sum())
        obs, _, _, _, _ = env.step(policy(obs))
    info = env.info()
    return RolloutResult(
        np.asarray(seeds),
        info["success"],
        info["subtask_success"],
        info["completion_time"],
        info["step"],
        steps,
        time.perf_counter() - t0,
    )


class ExpertPolicy:
    """A batched policy over one scripted expert per environment (re-seeded per episode by `reset`)."""

    def __init__(self, env: BatchedEnv, make: Callable[[int], object]):
        self.env = env
        self.make = make
        self.experts: list = []
        self.hold = env.layout.pack(np.zeros(env.layout.n_joints), np.zeros(3), np.eye(3))

    def reset(self, seeds: Sequence[int]) -> None:
        self.experts = [self.make(int(s)) for s in seeds]

    def __call__(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        out = np.empty((self.env.num_envs, self.env.layout.dim))
        for i, expert in enumerate(self.experts):
            if self.env.done[i]:
                out[i] = self.hold
            else:
                out[i] = expert.act({k: v[i] for k, v in obs.items()})
        return out
