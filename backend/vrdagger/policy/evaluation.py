"""Batched evaluation: N episodes per difficulty across `BatchedEnv` simulations, one batched policy call per query.

Every `n_action_steps` control steps the policy is queried once for all still-running simulations (one
`predict_action_chunk` of batch B), and each executes its chunk's actions open-loop until the next query
(Diffusion Policy's receding horizon). Observation histories are kept per simulation; at reset the first
observation is repeated, as in training. In rgb modes the images are rendered only for the steps that enter a
query's history (To of every Ta steps), with one offscreen renderer shared by all simulations.

Reported per difficulty: task success rate, subtask success rate (task-specific: partial rotation for Valve,
grasp for Drawer and Pan), completion time of the successful episodes, and the wall time. Episode seeds are
`seed + i`: pick a base far from the demonstration seeds (the default is 1_000_000).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np
import torch

from vrdagger.policy.modeling_diffusion import DiffusionPolicy
from vrdagger.policy.sim_adapter import policy_fields, sanitize_actions
from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT

EVAL_SEED = 1_000_000


@dataclass
class DifficultyResult:
    difficulty: str
    n_episodes: int
    success_rate: float
    subtask_rate: float
    completion_time_mean: float | None  # seconds, over successful episodes
    success: list[bool] = field(default_factory=list)
    subtask_success: list[bool] = field(default_factory=list)
    completion_time: list[float | None] = field(default_factory=list)
    seeds: list[int] = field(default_factory=list)
    wall_s: float = 0.0
    env_steps: int = 0
    policy_calls: int = 0


@dataclass
class EvaluationResult:
    task: str
    results: dict[str, DifficultyResult]
    wall_s: float

    def summary(self) -> dict:
        return {
            "task": self.task,
            "wall_s": self.wall_s,
            "difficulties": {
                d: {
                    k: v
                    for k, v in asdict(r).items()
                    if k not in ("success", "subtask_success", "completion_time", "seeds")
                }
                for d, r in self.results.items()
            },
        }

    def to_dict(self) -> dict:
        return {
            "task": self.task,
            "wall_s": self.wall_s,
            "difficulties": {d: asdict(r) for d, r in self.results.items()},
        }


class _BatchRenderer:
    """Renders cameras of batch simulations through one scratch MjData and one mujoco.Renderer."""

    def __init__(self, env, cameras: Sequence[str], size: tuple[int, int]) -> None:
        import mujoco

        from vrdagger.sim.rendering import offscreen_renderer
        from vrdagger.sim.state import STATE_SPEC

        self.mujoco, self.spec = mujoco, STATE_SPEC
        self.env, self.cameras = env, tuple(cameras)
        self.data = mujoco.MjData(env.model)
        self.renderer = offscreen_renderer(env.model, size)
        ix = env.index
        self.cam_ids = {"wrist": ix.wrist_camera, "external": ix.external_camera}

    def render(self, ids: np.ndarray) -> dict[str, np.ndarray]:
        h, w = self.renderer.height, self.renderer.width
        out = {f"image.{c}": np.zeros((len(ids), h, w, 3), np.uint8) for c in self.cameras}
        for k, i in enumerate(ids):
            self.mujoco.mj_setState(self.env.model, self.data, np.asarray(self.env.batch.state[i]), self.spec)
            self.mujoco.mj_forward(self.env.model, self.data)
            for cam in self.cameras:
                self.renderer.update_scene(self.data, camera=self.cam_ids[cam])
                out[f"image.{cam}"][k] = self.renderer.render()
        return out

    def close(self) -> None:
        self.renderer.close()


@dataclass(frozen=True)
class EvaluationOptions:
    """What an evaluation rolls out: `n_episodes` seeds (from `seed`) per difficulty of `task`, on `num_envs`
    simulations stepped by `nthread` threads (0: all cores); `num_inference_steps` overrides the DDIM steps."""

    task: str = "valve"
    n_episodes: int = 100
    difficulties: Sequence[str] = ("default",)
    seed: int = EVAL_SEED
    num_envs: int = 256
    nthread: int = 0
    num_inference_steps: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "difficulties", tuple(self.difficulties))

    @property
    def total_episodes(self) -> int:
        return self.n_episodes * len(self.difficulties)


def evaluate(
    policy: DiffusionPolicy,
    options: EvaluationOptions = EvaluationOptions(),
    *,
    embodiment: str = DEFAULT_EMBODIMENT,
    time_limit: float | None = None,
    image_size: tuple[int, int] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> EvaluationResult:
    """Roll the policy out on `options.n_episodes` seeds per difficulty; see the module docstring."""
    from vrdagger.sim.batched import BatchedEnv

    task, n_episodes, difficulties, seed = options.task, options.n_episodes, options.difficulties, options.seed
    num_inference_steps = options.num_inference_steps
    cfg = policy.config
    cameras = policy.shapes.cameras if cfg.uses_images else ()
    size = image_size or policy.shapes.image_size
    num_envs = max(1, min(options.num_envs, n_episodes))
    kwargs = {"time_limit": time_limit} if time_limit is not None else {}
    env = BatchedEnv(task, embodiment, num_envs=num_envs, nthread=options.nthread, **kwargs)
    renderer = _BatchRenderer(env, cameras, size) if cameras else None
    policy.eval()
    generator = torch.Generator(device=policy.device).manual_seed(seed)
    t_all = time.perf_counter()
    results = {}
    total = options.total_episodes
    done_count = 0
    try:
        for difficulty in difficulties:
            t0 = time.perf_counter()
            res = DifficultyResult(difficulty, n_episodes, 0.0, 0.0, None)
            for start in range(0, n_episodes, num_envs):
                seeds = [seed + i for i in range(start, start + num_envs)]
                steps, calls = rollout_batch(policy, env, renderer, seeds, difficulty, generator, num_inference_steps)
                info = env.info()
                keep = min(num_envs, n_episodes - start)
                res.env_steps += steps
                res.policy_calls += calls
                res.seeds += seeds[:keep]
                res.success += [bool(x) for x in info["success"][:keep]]
                res.subtask_success += [bool(x) for x in info["subtask_success"][:keep]]
                res.completion_time += [None if math.isnan(x) else float(x) for x in info["completion_time"][:keep]]
                done_count += keep
                if progress is not None:
                    progress(done_count, total)
            res.success_rate = float(np.mean(res.success))
            res.subtask_rate = float(np.mean(res.subtask_success))
            times = [t for t in res.completion_time if t is not None]
            res.completion_time_mean = float(np.mean(times)) if times else None
            res.wall_s = time.perf_counter() - t0
            results[difficulty] = res
    finally:
        if renderer is not None:
            renderer.close()
    return EvaluationResult(task, results, time.perf_counter() - t_all)


StepTap = Callable[[np.ndarray, np.ndarray, dict[str, np.ndarray], np.ndarray], None]
"""Called before every batched step: (active env ids, their state rows, their policy fields, their actions)."""


def rollout_batch(
    policy: DiffusionPolicy,
    env,
    renderer,
    seeds: list[int],
    difficulty: str,
    generator: torch.Generator,
    num_steps: int | None,
    tap: StepTap | None = None,
) -> tuple[int, int]:
    """One episode per simulation of `env` (seeds[i]); returns (env steps, policy calls). `tap` sees every step
    as it is taken (the active loop keeps the exact states of its rollouts through it)."""
    cfg = policy.config
    to, ta = cfg.n_obs_steps, cfg.n_action_steps
    n = env.num_envs
    ids = np.arange(n)
    obs = env.reset(seeds, difficulty)

    def fields_now(obs) -> dict[str, np.ndarray]:
        f = policy_fields(obs)
        if renderer is not None:
            f.update(renderer.render(ids))
        return f

    first = fields_now(obs)
    history = [first] * to  # oldest first; edge-padded at reset
    chunk = np.zeros((n, ta, env.layout.dim))
    keys = policy.obs_keys()
    steps = calls = 0
    for t in range(env.max_steps):
        active = np.flatnonzero(~env.done)
        if active.size == 0:
            break
        k = t % ta
        if k == 0:
            obs_batch = {key: torch.from_numpy(np.stack([h[key][active] for h in history], axis=1)) for key in keys}
            actions = policy.select_actions(obs_batch, num_steps=num_steps, generator=generator)
            chunk[active] = actions.double().cpu().numpy()
            calls += 1
        steps += active.size
        applied = sanitize_actions(chunk[:, k], env.layout.n_joints)
        if tap is not None:
            now = policy_fields(obs)
            tap(active, np.array(env.batch.state[active]), {key: v[active] for key, v in now.items()}, applied[active])
        obs, *_ = env.step(applied)
        # observations enter the history only when a query will read them (images are costly)
        needed = (ta - 1 - k) < to
        if needed:
            history = history[1:] + [fields_now(obs)]
        else:
            history = history[1:] + [history[-1]]
    return steps, calls
