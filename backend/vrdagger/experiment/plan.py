"""The plan of a run: every job it will run, in order, each with what it needs. `vrdagger experiment run
--dry-run` prints it; the runner executes it job by job and skips the ones whose result is stored.

Per task: the range calibration (when the preset calibrates), then per seed: the synthetic operator's
demonstrations on Default (one collection of the largest count, through the teleop path), BC on the base ones
(whose optimiser steps set every other model's budget), evaluated on Default and Hard; for each reviewing method a
chain of rounds from BC base (collection on Default), each round's policy evaluated; the uncertainty-signal check
on Corrective's first round; last, BC on the larger demonstration sets, each evaluated. The report comes last.

The chains come right after BC base because they are the only jobs that need its weights, which are not published
(`published_work`): a run continued on a new machine trains BC base again only while a chain of its cell is left,
so a cell's chains run in the session that trained BC base, not after two more trainings that need no base.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from vrdagger.experiment.presets import ExperimentPreset


@dataclass(frozen=True)
class Job:
    kind: str  # calibrate | demos | train | rounds | evaluate | signal
    task: str
    seed: int | None = None
    model: str | None = None  # bc<n> | <method>-r<k>; the method for a rounds job
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def key(self) -> str:
        """The job's name and the file its result is stored in (`run_state`)."""
        parts = [
            self.kind,
            self.task,
            *([self.model] if self.model else []),
            *([f"s{self.seed}"] if self.seed is not None else []),
        ]
        return "/".join(parts)

    def describe(self) -> str:
        details = " ".join(f"{k}={v}" for k, v in self.params.items())
        return f"{self.key:<34} {details}"


def bc_name(demos: int) -> str:
    return f"bc{demos}"


def round_name(method: str, rounds: int) -> str:
    return f"{method}-r{rounds}"


def _bc_jobs(task: str, seed: int, demos: int, training: dict[str, Any], evaluation: dict[str, Any]) -> list[Job]:
    """BC on the cell's first `demos` demonstrations, then its evaluation."""
    return [
        Job("train", task, seed, bc_name(demos), {**training, "demos": demos}),
        Job("evaluate", task, seed, bc_name(demos), {**evaluation, "queue": "sim"}),
    ]


def build_plan(
    preset: ExperimentPreset, tasks: tuple[str, ...] | None = None, seeds: tuple[int, ...] | None = None
) -> list[Job]:
    jobs: list[Job] = []
    train = {**preset.train}
    budget = (
        f"{preset.budget_epochs} epochs of {bc_name(preset.base_demos)}" if preset.budget_epochs else "preset epochs"
    )
    evaluation = {"episodes": preset.eval_episodes, "difficulties": "default,hard", "envs": preset.eval_envs}
    for task in tasks or preset.tasks:
        if preset.calibrate:
            jobs.append(
                Job(
                    "calibrate",
                    task,
                    params={"policy": f"{bc_name(preset.base_demos)} s0", **preset.calibration.__dict__},
                )
            )
        for seed in seeds or preset.seeds:
            demos_params = {"demos": max(preset.demo_counts), "difficulty": "default", "by": "synthetic operator"}
            jobs.append(Job("demos", task, seed, params=demos_params))
            training = {**train, "steps": budget, "queue": "training", "device": preset.train_device}
            jobs.extend(_bc_jobs(task, seed, preset.base_demos, training, evaluation))
            for method in preset.methods:
                jobs.append(
                    Job(
                        "rounds",
                        task,
                        seed,
                        method,
                        {
                            "start": bc_name(preset.base_demos),
                            "rounds": max(preset.rounds),
                            "corrections_per_round": preset.corrections_per_round,
                            "reviews_per_batch": preset.reviews_per_batch,
                            "rollouts_per_batch": preset.rollouts_per_batch,
                            "retrain": f"{train} {budget}",
                            "queues": "sim,training + synthetic operator",
                        },
                    )
                )
                for k in preset.rounds:
                    jobs.append(Job("evaluate", task, seed, round_name(method, k), {**evaluation, "queue": "sim"}))
            if "corrective" in preset.methods:
                jobs.append(Job("signal", task, seed, params={"round": 1, "successes_scored": preset.signal_successes}))
            for demos in preset.demo_counts:
                if demos != preset.base_demos:
                    jobs.extend(_bc_jobs(task, seed, demos, training, evaluation))
    return jobs


def format_plan(preset: ExperimentPreset, jobs: list[Job]) -> str:
    head = [
        f"experiment preset {preset.name}: {len(jobs)} jobs",
        f"tasks {', '.join(sorted({j.task for j in jobs}))}; seeds {', '.join(str(s) for s in preset.seeds)}; "
        f"models {', '.join(preset.configurations)}",
        "",
    ]
    return "\n".join(head + [job.describe() for job in jobs]) + "\n"
