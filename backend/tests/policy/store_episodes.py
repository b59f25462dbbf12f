"""Scripted-expert episodes of a real task recorded into the real store and database, step by step as the live
session records them (sim_state, joint targets, wrist deltas). Shared with the API and worker tests."""

from __future__ import annotations

import mujoco
import numpy as np

from vrdagger.data.episode_meta import EpisodeMeta
from vrdagger.data.recorder import EpisodeRecorder
from vrdagger.data.step_record import StepRecord
from vrdagger.operators.experts import make_expert
from vrdagger.sim.env import VRDaggerEnv


def record_expert_episodes(
    store,
    database,
    n: int,
    task: str = "valve",
    steps: int = 16,
    seed: int = 0,
    embodiment: str = "xhand_right",
    **meta,
) -> list[str]:
    """Record `n` episodes of `steps` control steps; `meta` overrides the EpisodeMeta fields (e.g. task_id)."""
    env = VRDaggerEnv(task, embodiment)
    ids = []
    try:
        for i in range(n):
            expert = make_expert(env, seed=seed + i)
            obs, _ = env.reset(seed=seed + i)
            fields = {
                "kind": "demo",
                "task_id": task,
                "embodiment_id": embodiment,
                "seed": seed + i,
                "control_hz": 1.0 / env.control_dt,
                "sim_signature": env.signature,
                "sim_state_spec": int(mujoco.mjtState.mjSTATE_INTEGRATION),
                "joint_names": list(env.embodiment.joint_names),
                **meta,
            }
            recorder = EpisodeRecorder(store, database, EpisodeMeta(**fields), background_writes=False)
            recorder.add_segment("human", "demo")
            n_joints = env.layout.n_joints
            for _ in range(steps):
                action = expert.act(obs)
                state = env.get_state().vector
                recorder.append(
                    StepRecord(
                        sim_time=float(state[0]),
                        proprio=np.concatenate([obs["hand_qpos"], obs["ee_pose"]]),
                        joint_targets=action[:n_joints],
                        ee_delta=action[n_joints:],
                        sim_state=state,
                    )
                )
                obs, *_ = env.step(action)
            recorder.finish(success=False)
            ids.append(recorder.id)
    finally:
        env.close()
    return ids
