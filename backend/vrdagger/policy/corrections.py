"""A correction as training data: the parent rollout's steps just before the takeover as observation history,
then the correction's own steps, with only the correction's (the human segment's) actions learnt.

The policy conditions on `n_obs_steps` observations; a correction's first step was preceded by the rollout's
states up to the takeover step, so those are its history (the correction starts from the rollout's state at
`takeover_step` exactly). The prefix's actions are the policy's own and are masked out of training
(`train_mask`, `vrdagger.policy.dataset`).
"""

from __future__ import annotations

import numpy as np

from vrdagger.data.database import Database
from vrdagger.data.store import EpisodeStore
from vrdagger.policy.dataset import DatasetError
from vrdagger.policy.store_adapter import episode_from_store

CORRECTION_KINDS = ("correction", "hil_correction")


def training_episode(
    store: EpisodeStore, database: Database, episode_id: str, history_steps: int, task: str | None = None
) -> dict[str, np.ndarray]:
    """The store episode's training fields; a correction gets its parent's `history_steps` steps before the
    takeover prepended (masked out of training), any other episode comes as it is."""
    from vrdagger.data.episodes import NotFound, get_episode

    try:
        with database.session() as db:
            row = get_episode(db, episode_id)
            kind, parent, step = row.kind, row.parent_episode_id, row.takeover_step
    except NotFound:
        raise DatasetError(f"episode {episode_id} is not in the database") from None
    fields = episode_from_store(store, database, episode_id, task)
    if kind not in CORRECTION_KINDS or history_steps <= 0:
        return fields
    if parent is None or step is None:
        raise DatasetError(f"correction {episode_id} names no parent rollout and takeover step")
    before = episode_from_store(store, database, parent, task)
    start = max(0, step - history_steps)
    prefix = {key: before[key][start:step] for key in fields}
    joined = {key: np.concatenate([prefix[key], fields[key]]) for key in fields}
    joined["train_mask"] = np.r_[np.zeros(step - start, dtype=bool), np.ones(len(fields["action"]), dtype=bool)]
    return joined
