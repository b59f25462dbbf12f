"""Training progress into the database: the `TrainingCallback` that writes `TrainingRun` and `Checkpoint` rows.

    callback = DatabaseProgress(database, run_id, data_dir)
    train(config, episodes, run_dir, callbacks=[callback])

`on_start` marks the run running (config and dataset size in `config`), every epoch sets `progress` (0..1) and
appends {"epoch", "step", "loss", "lr", "epoch_time_s"} to `curve`, every checkpoint adds a `Checkpoint` row
(path relative to DATA_DIR when inside it). `finish` / `fail` close the run. Epoch writes are throttled to one
per `min_interval_s` (the curve stays complete: it is written whole each time).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from vrdagger.policy.training import EpochReport, TrainingCallback


class DatabaseProgress(TrainingCallback):
    def __init__(self, database, run_id: str, data_dir: str | Path | None = None, min_interval_s: float = 1.0):
        self.database, self.run_id = database, run_id
        self.data_dir = Path(data_dir).resolve() if data_dir else None
        self.min_interval_s = min_interval_s
        self.curve: list[dict[str, Any]] = []
        self._last_write = 0.0
        self.final_checkpoint_id: str | None = None

    def _run(self, session):
        from vrdagger.data.models import TrainingRun

        run = session.get(TrainingRun, self.run_id)
        if run is None:
            run = TrainingRun(id=self.run_id)
            session.add(run)
        return run

    def on_start(self, run_dir, config, resumed_from_epoch, total_epochs, dataset) -> None:
        with self.database.session() as s:
            run = self._run(s)
            self.curve = list(run.curve or [])[:resumed_from_epoch]
            run.status = "running"
            run.config = {**config.to_dict(), "dataset": dataset, "run_dir": str(run_dir)}
            run.progress = resumed_from_epoch / max(total_epochs, 1)
            run.curve = list(self.curve)

    def on_epoch(self, report: EpochReport) -> None:
        point = {
            "epoch": report.epoch,
            "step": report.step,
            "loss": report.loss,
            "lr": report.lr,
            "epoch_time_s": report.epoch_time_s,
        }
        if self.curve and self.curve[-1]["epoch"] == report.epoch:  # written by on_checkpoint: complete it
            self.curve[-1] = point
        else:
            self.curve.append(point)
        now = time.monotonic()
        if now - self._last_write < self.min_interval_s and report.epoch < report.epochs:
            return
        self._last_write = now
        with self.database.session() as s:
            run = self._run(s)
            run.progress = report.epoch / report.epochs
            run.curve = list(self.curve)

    def on_checkpoint(self, path, epoch, step, loss, final) -> None:
        from vrdagger.data.models import Checkpoint

        path = Path(path).resolve()
        shown = (
            str(path.relative_to(self.data_dir)) if self.data_dir and path.is_relative_to(self.data_dir) else str(path)
        )
        if not final and not (self.curve and self.curve[-1]["epoch"] == epoch):
            # the checkpoint's epoch comes before its on_epoch; the curve goes to the database with the row, so
            # that a run killed before the next (throttled) curve write resumes with every epoch up to here
            self.curve.append({"epoch": epoch, "step": step, "loss": None if loss != loss else float(loss)})
        with self.database.session() as s:
            if not final:
                self._run(s).curve = list(self.curve)
            row = Checkpoint(
                training_run_id=self.run_id,
                path=shown,
                epoch=epoch,
                step=step,
                loss=None if loss != loss else float(loss),
            )
            s.add(row)
            s.flush()
            if final:
                self.final_checkpoint_id = row.id

    def finish(self) -> None:
        from vrdagger.data.models import utc_now

        with self.database.session() as s:
            run = self._run(s)
            run.status, run.progress, run.finished_at, run.curve = "done", 1.0, utc_now(), list(self.curve)

    def fail(self, error: str) -> None:
        from vrdagger.data.models import utc_now

        with self.database.session() as s:
            run = self._run(s)
            run.status, run.error, run.finished_at = "failed", error, utc_now()


def record_evaluation(database, checkpoint_id: str, task: str, result) -> list[str]:
    """One `Evaluation` row per difficulty of an `EvaluationResult`; returns their ids."""
    from vrdagger.data.models import Evaluation

    ids = []
    with database.session() as s:
        for difficulty, r in result.results.items():
            row = Evaluation(
                checkpoint_id=checkpoint_id,
                task_id=None,
                difficulty=difficulty,
                n_episodes=r.n_episodes,
                success_rate=r.success_rate,
                subtask_success={
                    "rate": r.subtask_rate,
                    "completion_time_mean": r.completion_time_mean,
                    "task": task,
                    "seeds": [r.seeds[0], r.seeds[-1]] if r.seeds else [],
                },
            )
            s.add(row)
            s.flush()
            ids.append(row.id)
    return ids
