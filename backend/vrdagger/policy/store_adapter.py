"""Episodes from the data engineer's episode store (`vrdagger.data.store`) in the policy's episode format.

The store keeps per step `proprio`, `joint_targets`, `ee_delta` (the wrist command in the current end-effector
frame: 3 position + 6D rotation), `sim_state` (mjSTATE_INTEGRATION) and `camera/<name>` images. The policy's
fields are recomputed from `sim_state` through the task's environment (`VRDaggerEnv.observe`), so they are the
very numbers a rollout sees (`sim_adapter.policy_fields`), and the action is [joint_targets, ee_delta]. Which
task and hand an episode was recorded with is the database row's (`Episode.task_id`, `Episode.embodiment_id`).

Uncertainty traces are written beside the store, not into the (finalised, immutable) episode directory:
``DATA_DIR/uncertainty/<episode id>.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from vrdagger.data.database import Database
from vrdagger.data.durable_files import write_text_atomic
from vrdagger.data.paths import trace_path
from vrdagger.data.store import EpisodeStore
from vrdagger.data.store_errors import EpisodeNotFound
from vrdagger.policy.dataset import DatasetError
from vrdagger.policy.sim_adapter import policy_fields
from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT


def _recorded_with(database: Database, episode_id: str) -> tuple[str | None, str | None]:
    from vrdagger.data.episodes import NotFound, get_episode

    try:
        with database.session() as db:
            row = get_episode(db, episode_id)
            return row.task_id, row.embodiment_id
    except NotFound:
        raise DatasetError(f"episode {episode_id} is not in the database") from None


def episode_from_store(
    store: EpisodeStore,
    database: Database,
    episode_id: str,
    task: str | None = None,
    embodiment: str | None = None,
    render: tuple[str, ...] = (),
) -> dict[str, np.ndarray]:
    """The episode's policy fields; `task` / `embodiment` override the row's (needed where the row has none);
    `render`: cameras rendered from the recorded states (a live recording stores none), at the scripted demos'
    image size."""
    import mujoco

    from vrdagger.sim.env import VRDaggerEnv
    from vrdagger.sim.state import STATE_SPEC

    row_task, row_embodiment = _recorded_with(database, episode_id)
    task = task or row_task
    if not task:
        raise DatasetError(f"episode {episode_id}: its row names no task; pass the task")
    try:
        reader = store.open(episode_id)
    except EpisodeNotFound as error:
        raise DatasetError(str(error)) from None
    missing = [f for f in ("sim_state", "joint_targets", "ee_delta") if not reader.has(f)]
    if missing:
        raise DatasetError(f"episode {episode_id} lacks {', '.join(missing)}")
    env = VRDaggerEnv(task, embodiment or row_embodiment or DEFAULT_EMBODIMENT, cameras=render)  # default hand
    try:
        states = reader.read("sim_state")
        if states.shape[1:] != (mujoco.mj_stateSize(env.model, STATE_SPEC),):
            raise DatasetError(
                f"episode {episode_id}: sim_state has {states.shape[1:]} numbers per step, the "
                f"{task} scene needs {mujoco.mj_stateSize(env.model, STATE_SPEC)}"
            )
        rows = []
        for vec in states:
            mujoco.mj_setState(env.model, env.data, np.ascontiguousarray(vec, dtype=np.float64), STATE_SPEC)
            mujoco.mj_forward(env.model, env.data)
            rows.append(policy_fields(env.observe(), render))
    finally:
        env.close()
    episode = {k: np.stack([r[k] for r in rows]) for k in rows[0]} if rows else {}
    episode["action"] = np.concatenate([reader.read("joint_targets"), reader.read("ee_delta")], axis=1)
    for cam in [c for c in reader.cameras if c not in render]:
        episode[f"image.{cam}"] = reader.camera(cam)
    return episode


def write_trace(data_dir: str | Path, episode_id: str, trace: np.ndarray, info: dict) -> Path:
    path = trace_path(data_dir, episode_id)
    write_text_atomic(path, json.dumps({"episode_id": episode_id, **info, "trace": [float(x) for x in trace]}))
    return path
