"""Policy tasks: train (resumable), evaluate, score. Thin wrappers over `vrdagger.policy`.

A training task killed mid-run (worker crash, SIGKILL) is redelivered (acks_late) and resumes from the run
directory's last checkpoint; progress and loss curves go to the `training_runs` row, checkpoints to
`checkpoints`, evaluations to `evaluations`.
"""

from __future__ import annotations

from pathlib import Path

from celery import shared_task

from vrdagger.data.database import Database
from vrdagger.settings import get_settings


def _progress(task, **meta) -> None:
    if task.request.id:
        task.update_state(state="PROGRESS", meta=meta)


@shared_task(name="vrdagger.policy.train", bind=True, acks_late=True)
def train(self, run_id: str, config: dict, task: str = "valve", demos: int = 50, episode_ids: list | None = None,
          run_dir: str | None = None, database_url: str | None = None, data_dir: str | None = None) -> dict:
    """Train run `run_id` with `config` (a DiffusionConfig dict, or {"preset": name, **overrides})."""
    from vrdagger.policy.configuration_diffusion import DiffusionConfig
    from vrdagger.policy.tracking import DatabaseProgress
    from vrdagger.policy.training import TrainingCallback
    from vrdagger.policy.training import train as train_policy

    settings = get_settings()
    root = Path(data_dir or settings.data_dir)
    database = Database(database_url or settings.resolved_database_url)
    tracker = DatabaseProgress(database, run_id, root)
    try:
        raw = dict(config)
        cfg = DiffusionConfig.preset(raw.pop("preset"), **raw) if "preset" in raw else DiffusionConfig.from_dict(raw)
        if episode_ids:
            from vrdagger.policy.store_adapter import episode_from_store

            episodes = [episode_from_store(root, e, task)[0] for e in episode_ids]
        else:
            from vrdagger.policy.demos import collect_expert_demos

            cameras = ("wrist", "external") if cfg.uses_images else ()
            episodes = collect_expert_demos(task, demos, seed=cfg.seed, cameras=cameras).episodes
        celery_task = self

        class CeleryProgress(TrainingCallback):
            def on_epoch(self, report) -> None:
                _progress(celery_task, epoch=report.epoch, epochs=report.epochs, loss=report.loss)

        result = train_policy(cfg, episodes, Path(run_dir) if run_dir else root / "runs" / run_id,
                              callbacks=[tracker, CeleryProgress()], meta={"task": task, "run_id": run_id})
        tracker.finish()
        return {"run_id": run_id, "checkpoint": str(result.final_checkpoint),
                "checkpoint_id": tracker.final_checkpoint_id, "epochs": result.epochs, "steps": result.steps,
                "resumed_from_epoch": result.resumed_from_epoch}
    except Exception as error:
        tracker.fail(f"{type(error).__name__}: {error}")
        raise
    finally:
        database.dispose()


@shared_task(name="vrdagger.policy.evaluate", bind=True)
def evaluate(self, checkpoint: str, checkpoint_id: str | None = None, task: str = "valve", n_episodes: int = 100,
             difficulties: list | None = None, seed: int = 1_000_000, num_envs: int = 256,
             database_url: str | None = None) -> dict:
    from vrdagger.policy.checkpoint import load_policy
    from vrdagger.policy.evaluation import evaluate as run_evaluation
    from vrdagger.policy.tracking import record_evaluation

    policy = load_policy(checkpoint)
    result = run_evaluation(policy, task, n_episodes, tuple(difficulties or ("default",)), seed=seed,
                            num_envs=num_envs, progress=lambda d, n: _progress(self, done=d, total=n))
    out = result.summary()
    if checkpoint_id:
        database = Database(database_url or get_settings().resolved_database_url)
        try:
            out["evaluation_ids"] = record_evaluation(database, checkpoint_id, task, result)
        finally:
            database.dispose()
    return out


@shared_task(name="vrdagger.policy.score", bind=True)
def score(self, episode_id: str, checkpoint: str, task: str | None = None, n_passes: int | None = None,
          over: str | None = None, data_dir: str | None = None) -> dict:
    from vrdagger.policy.checkpoint import load_policy
    from vrdagger.policy.mc_dropout import MCDropoutScorer
    from vrdagger.policy.peaks import top_peaks
    from vrdagger.policy.store_adapter import episode_from_store, write_trace

    root = Path(data_dir or get_settings().data_dir)
    scorer = MCDropoutScorer(load_policy(checkpoint), n_passes, over)
    fields, _ = episode_from_store(root, episode_id, task)
    trace = scorer.score_episode(fields, progress=lambda d, n: _progress(self, done=d, total=n))
    peaks = top_peaks(trace, 3)
    path = write_trace(root, episode_id, trace, {"checkpoint": checkpoint, "n_passes": scorer.n_passes,
                                                 "over": scorer.over, "peaks": peaks})
    return {"episode_id": episode_id, "steps": len(trace), "peaks": peaks, "trace_path": str(path)}
