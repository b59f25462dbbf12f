"""The evaluation job: a checkpoint rolled out on N seeds per difficulty, recorded against its Checkpoint row."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from vrdagger.policy.evaluation import EVAL_SEED, EvaluationResult
from vrdagger.policy.jobs.place import DataPlace


@dataclass(frozen=True)
class EvaluatedCheckpoint:
    result: EvaluationResult
    evaluation_ids: list[str] | None  # the Evaluation rows (one per difficulty) when a checkpoint_id was given


def evaluate_job(
    checkpoint: str | Path,
    *,
    place: DataPlace,
    task: str = "valve",
    n_episodes: int = 100,
    difficulties: Sequence[str] = ("default",),
    seed: int = EVAL_SEED,
    num_envs: int = 256,
    nthread: int = 0,
    ddim_steps: int | None = None,
    checkpoint_id: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> EvaluatedCheckpoint:
    """Batched rollouts (`evaluation.evaluate`); `progress(done, total)` in episodes, (0, total) once the policy
    is loaded. With `checkpoint_id` the result becomes Evaluation rows of that checkpoint."""
    from vrdagger.policy.checkpoint import load_policy
    from vrdagger.policy.evaluation import evaluate
    from vrdagger.policy.tracking import record_evaluation

    policy = load_policy(checkpoint)
    difficulties = tuple(difficulties)
    if progress is not None:
        progress(0, n_episodes * len(difficulties))
    result = evaluate(
        policy,
        task,
        n_episodes,
        difficulties,
        seed=seed,
        num_envs=num_envs,
        nthread=nthread,
        num_inference_steps=ddim_steps,
        progress=progress,
    )
    if not checkpoint_id:
        return EvaluatedCheckpoint(result, None)
    with place.open_database() as database:
        return EvaluatedCheckpoint(result, record_evaluation(database, checkpoint_id, task, result))
