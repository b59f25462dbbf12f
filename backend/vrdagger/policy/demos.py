"""Scripted-expert demonstrations in the policy's episode format (`dataset.Episode`), batched.

`collect_expert_demos("valve", 50)` runs the task's scripted expert (`vrdagger.operators.experts`) in a
`BatchedEnv` on seeds seed, seed + 1, ... and keeps the first `n` successful episodes. Each episode holds, per
control step, the policy fields of the observation the expert saw (`sim_adapter.policy_fields`) and the action it
took; `Demos.seeds` are the seeds of the kept episodes, in order. Camera images need the single environment
(the batched one does not render): `cameras=("wrist", "external")` switches to `VRDaggerEnv` episode by episode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vrdagger.policy.sim_adapter import policy_fields
from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT


@dataclass
class Demos:
    episodes: list[dict[str, np.ndarray]]
    seeds: list[int]
    attempts: int


def collect_expert_demos(
    task: str = "valve",
    n: int = 50,
    difficulty: str = "default",
    seed: int = 0,
    num_envs: int = 32,
    nthread: int = 0,
    cameras: tuple[str, ...] = (),
    image_size: tuple[int, int] = (96, 96),
    max_attempts: int | None = None,
    embodiment: str = DEFAULT_EMBODIMENT,
) -> Demos:
    from vrdagger.operators.experts import make_expert

    max_attempts = max_attempts or 4 * n
    if cameras:
        return _collect_single(task, n, difficulty, seed, cameras, image_size, max_attempts, embodiment)
    from vrdagger.sim.batched import BatchedEnv

    env = BatchedEnv(task, embodiment, num_envs=num_envs, nthread=nthread)
    episodes, seeds, attempts = [], [], 0
    next_seed = seed
    while len(episodes) < n and attempts < max_attempts:
        batch_seeds = list(range(next_seed, next_seed + num_envs))
        next_seed += num_envs
        experts = [make_expert(env, seed=s) for s in batch_seeds]
        obs = env.reset(batch_seeds, difficulty)
        rows: list[list[tuple[dict, np.ndarray]]] = [[] for _ in batch_seeds]
        hold = env.layout.pack(np.zeros(env.layout.n_joints), np.zeros(3), np.eye(3))
        for _ in range(env.max_steps):
            if env.done.all():
                break
            fields = policy_fields(obs)
            actions = np.tile(hold, (num_envs, 1))
            for i, expert in enumerate(experts):
                if not env.done[i]:
                    actions[i] = expert.act({k: v[i] for k, v in obs.items()})
                    rows[i].append(({k: v[i] for k, v in fields.items()}, actions[i].copy()))
            obs, *_ = env.step(actions)
        success = env.info()["success"]
        for i, s in enumerate(batch_seeds):
            attempts += 1
            if success[i] and len(episodes) < n:
                episodes.append(_stack(rows[i]))
                seeds.append(s)
    return Demos(episodes, seeds, attempts)


def _collect_single(task, n, difficulty, seed, cameras, image_size, max_attempts, embodiment) -> Demos:
    from vrdagger.operators.experts import make_expert
    from vrdagger.sim.env import VRDaggerEnv

    env = VRDaggerEnv(task, embodiment, cameras=cameras, image_size=image_size)
    episodes, seeds, attempts = [], [], 0
    s = seed
    try:
        while len(episodes) < n and attempts < max_attempts:
            expert = make_expert(env, seed=s)
            obs, info = env.reset(seed=s, difficulty=difficulty)
            rows = []
            for _ in range(env.max_steps):
                action = expert.act(obs)
                rows.append((policy_fields(obs, cameras), action))
                obs, _, terminated, truncated, info = env.step(action)
                if terminated or truncated:
                    break
            attempts += 1
            if info["success"]:
                episodes.append(_stack(rows))
                seeds.append(s)
            s += 1
    finally:
        env.close()
    return Demos(episodes, seeds, attempts)


def _stack(rows: list[tuple[dict, np.ndarray]]) -> dict[str, np.ndarray]:
    out = {k: np.stack([r[0][k] for r in rows]) for k in rows[0][0]}
    out["action"] = np.stack([r[1] for r in rows]).astype(np.float32)
    return out
