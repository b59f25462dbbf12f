"""Runs a plan job by job on the run's own worker, skipping every job whose result is stored (`run_state`).

Training and evaluation go to the worker as `vrdagger.policy.train` / `vrdagger.policy.evaluate`; a method's
rounds go stage by stage (`method_rounds`); calibration and the signal check's bisection run here. A fixed
training compute: every model gets the optimiser steps of `budget_epochs` epochs of BC on the base
demonstrations of its task and seed (`active.retraining.epochs_for_steps`), retrained round policies too.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path

from vrdagger.experiment.plan import Job, bc_name
from vrdagger.experiment.presets import ExperimentPreset
from vrdagger.experiment.run_state import RunDir
from vrdagger.experiment.workers import RunWorker
from vrdagger.policy.evaluation import EVAL_SEED
from vrdagger.policy.jobs.place import DataPlace
from vrdagger.sim.tasks.ranges import RANGES_ENV, active_overlay, write_overlay

CHAIN_SEED = 5_000  # a chain's rollouts start at CHAIN_SEED + 1000 * seed: apart from demos and held-out starts


def _prepared(place: DataPlace) -> DataPlace:
    from vrdagger.data.migrate import upgrade
    from vrdagger.sim.catalog import sync_catalog

    place.data_dir.mkdir(parents=True, exist_ok=True)
    upgrade(place.database_url)
    with place.open_database() as database:
        sync_catalog(database)
    return place


def _run_id(key: str) -> str:
    return hashlib.sha256(key.encode()).hexdigest()[:32]


class Runner:
    def __init__(self, preset: ExperimentPreset, run: RunDir, note: Callable[[str], None]) -> None:
        self.preset, self.run, self._note = preset, run, note
        self.worker: RunWorker | None = None
        self.job: Job | None = None

    def note(self, line: str) -> None:
        self.run.note(self.job.key if self.job else None, line)
        self._note(line)

    # ---- shared figures --------------------------------------------------------------------------------------
    def _spec(self, seed: int) -> dict:
        return {**self.preset.train, "seed": seed}

    def demo_windows(self, task: str, seed: int) -> dict[int, int]:
        """Training samples (windows) of BC on each demonstration count: every demo step is learnt."""
        lengths = self.demo_lengths(task, seed)
        return {n: sum(lengths[:n]) for n in self.preset.demo_counts}

    def demo_lengths(self, task: str, seed: int) -> list[int]:
        """The steps of each scripted demonstration BC of this task and seed trains on, in order."""
        scales = active_overlay().get(task, {})
        ranges = "-".join(f"{d}{scales[d]:.4g}" for d in sorted(scales)) or "shipped"
        key = f"windows/{task}/s{seed}/{ranges}"  # the demos differ with the ranges they start from
        stored = self.run.result(key)
        if stored is None:
            from vrdagger.policy.demos import collect_expert_demos

            self.note(f"{task} s{seed}: counting the demonstrations' steps")
            # the call `inputs.scripted_demos` makes for training (same seeds, same order): the same episodes
            demos = collect_expert_demos(task, max(self.preset.demo_counts), seed=seed)
            lengths = [len(ep["action"]) for ep in demos.episodes]
            stored = {"lengths": lengths}
            self.run.save_result(key, stored)
        return list(stored["lengths"])

    def gradient_steps(self, task: str, seed: int) -> int | None:
        if self.preset.budget_epochs is None:
            return None
        from vrdagger.policy.jobs.inputs import config_from

        batch = config_from(self._spec(seed)).batch_size
        per_epoch = -(-self.demo_windows(task, seed)[self.preset.base_demos] // batch)
        return self.preset.budget_epochs * per_epoch

    # ---- jobs ------------------------------------------------------------------------------------------------
    def train(self, task: str, seed: int, demos: int, run_dir: Path, place: DataPlace) -> dict:
        from vrdagger.active.retraining import epochs_for_steps
        from vrdagger.policy.jobs.inputs import config_from

        spec = self._spec(seed)
        steps = self.gradient_steps(task, seed)
        if steps is not None:
            spec["epochs"] = epochs_for_steps(steps, self.demo_windows(task, seed)[demos], config_from(spec).batch_size)
        self.note(f"training {task} BC on {demos} demos (seed {seed}, {spec.get('epochs', 'preset')} epochs)")
        assert self.worker is not None
        out = self.worker.call(
            "vrdagger.policy.train",
            {
                "run_id": _run_id(str(run_dir)),
                "config": spec,
                "task": task,
                "demos": demos,
                "run_dir": str(run_dir),
                "database_url": place.database_url,
                "data_dir": str(place.data_dir),
            },
            "training",
        )
        lengths = self.demo_lengths(task, seed)[:demos]
        return {
            **out,
            "gradient_steps_budget": steps,
            "config": spec,
            "demo_steps_mean": sum(lengths) / len(lengths) if lengths else None,
        }

    def checkpoint(self, task: str, seed: int, model: str) -> str:
        if model.startswith("bc"):
            found = self.run.result(f"train/{task}/{model}/s{seed}")
            assert found is not None, f"{model} of {task} s{seed} is not trained"
            return found["checkpoint"]
        method, rounds = model.rsplit("-r", 1)
        chain = self.run.result(f"rounds/{task}/{method}/s{seed}")
        assert chain is not None, f"the {method} rounds of {task} s{seed} did not run"
        return next(r["checkpoint"] for r in chain["rounds"] if r["index"] == int(rounds))

    def calibrate(self, job: Job) -> dict:
        from vrdagger.experiment.calibration import calibrate_task

        place = _prepared(self.run.place("bc"))
        base = self.preset.base_demos
        trained = self.run.result(f"calibration-policy/{job.task}")
        if trained is None:
            # the policy calibration holds fixed: BC on the base demos of the shipped ranges (this task is not in
            # the run's overlay yet), seed 0
            trained = self.train(job.task, 0, base, self.run.root / "calibration" / job.task / bc_name(base), place)
            self.run.save_result(f"calibration-policy/{job.task}", trained)
        result = calibrate_task(
            job.task,
            Path(trained["checkpoint"]),
            self.preset.calibration,
            self.preset.eval_envs,
            self.run.root / "calibration" / job.task / "candidate-ranges.json",
            self.note,
        )
        overlay = active_overlay()
        overlay[job.task] = {d: r["scale"] for d, r in result.items()}
        write_overlay(self.run.ranges_path, overlay)
        return {"checkpoint": trained["checkpoint"], "difficulties": result}

    def evaluate(self, job: Job) -> dict:
        assert job.seed is not None and job.model is not None and self.worker is not None
        checkpoint = self.checkpoint(job.task, job.seed, job.model)
        self.note(
            f"evaluating {job.model} of {job.task} s{job.seed} on {self.preset.eval_episodes} starts per difficulty"
        )
        summary = self.worker.call(
            "vrdagger.policy.evaluate",
            {
                "checkpoint": checkpoint,
                "task": job.task,
                "n_episodes": self.preset.eval_episodes,
                "difficulties": ["default", "hard"],
                "seed": EVAL_SEED,
                "num_envs": self.preset.eval_envs,
            },
            "sim",
        )
        return {"checkpoint": checkpoint, "seed_base": EVAL_SEED, **summary}

    def rounds(self, job: Job) -> dict:
        from vrdagger.active.budgets import RoundBudgets
        from vrdagger.active.loop_settings import LoopSettings
        from vrdagger.experiment.method_rounds import Chain, run_chain

        assert job.seed is not None and job.model is not None and self.worker is not None
        p = self.preset
        steps = self.gradient_steps(job.task, job.seed)
        train = {**self._spec(job.seed), **({"gradient_steps": steps} if steps is not None else {})}
        name = f"{job.task}-{job.model}-s{job.seed}"
        chain = Chain(
            place=_prepared(self.run.place(name)),
            task=job.task,
            budgets=RoundBudgets(
                corrections_per_round=p.corrections_per_round,
                reviews_per_batch=p.reviews_per_batch,
                retrain_after_samples=p.corrections_per_round,
            ),
            settings=LoopSettings(
                method=job.model,
                rollouts_per_batch=p.rollouts_per_batch,
                batch_size=p.rollout_unit,
                num_envs=p.rollout_unit,
                nthread=p.nthread,
                n_passes=p.n_passes,
                train=train,
                demos=p.base_demos,
            ),
            seed=CHAIN_SEED + 1000 * job.seed,
            rounds=max(p.rounds),
            max_batches=p.max_batches,
        )
        base = Path(self.checkpoint(job.task, job.seed, bc_name(p.base_demos)))
        rounds = run_chain(chain, base, self.worker, lambda line: self.note(f"{name}: {line}"))
        return {"place": name, "rounds": rounds, "gradient_steps_budget": steps}

    def signal(self, job: Job) -> dict:
        from vrdagger.experiment.signal_check import check_round

        assert job.seed is not None and self.worker is not None
        chain = self.run.result(f"rounds/{job.task}/corrective/s{job.seed}")
        assert chain is not None
        first = next(r for r in chain["rounds"] if r["index"] == 1)
        place = self.run.place(chain["place"])
        checkpoint = str(place.data_dir / "runs" / "base.pt")  # round 1 rolled out (and was scored by) BC base
        return check_round(
            place,
            first["round_id"],
            checkpoint,
            job.task,
            job.seed,
            self.preset.signal_successes,
            self.preset.n_passes,
            self.worker,
            self.note,
        )

    def run_job(self, job: Job) -> dict:
        if job.kind == "calibrate":
            return self.calibrate(job)
        if job.kind == "train":
            assert job.seed is not None and job.model is not None
            place = _prepared(self.run.place("bc"))
            demos = int(job.model[2:])
            return self.train(
                job.task, job.seed, demos, self.run.root / "models" / f"{job.task}-{job.model}-s{job.seed}", place
            )
        if job.kind == "evaluate":
            return self.evaluate(job)
        if job.kind == "rounds":
            return self.rounds(job)
        if job.kind == "signal":
            return self.signal(job)
        raise ValueError(f"unknown job kind {job.kind!r}")

    # ---- the run ---------------------------------------------------------------------------------------------
    def execute(
        self, jobs: list[Job], max_jobs: int | None = None, progress: Callable[[Job, bool], None] | None = None
    ) -> int:
        """Run the jobs not done yet (at most `max_jobs`); the number run."""
        if not self.run.ranges_path.is_file():
            write_overlay(self.run.ranges_path, {})
        os.environ[RANGES_ENV] = str(self.run.ranges_path)  # this process samples as the worker does
        done = 0
        with RunWorker(self.run.worker_dir, self.run.ranges_path, self.preset.worker_concurrency) as worker:
            self.worker = worker
            for job in jobs:
                if self.run.result(job.key) is not None:
                    if progress:
                        progress(job, False)
                    continue
                if max_jobs is not None and done >= max_jobs:
                    break
                self.job = job
                self.note(f"{job.key}: started")
                self.run.save_result(job.key, self.run_job(job))
                done += 1
                if progress:
                    progress(job, True)
            self.job = None
        self.run.note(None, "finished" if all(self.run.result(j.key) for j in jobs) else "stopped")
        return done
