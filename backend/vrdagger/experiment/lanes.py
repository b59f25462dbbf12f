"""What is left of an experiment, split into streams that run side by side (`vrdagger experiment lanes`).

One `vrdagger experiment run` uses about one core (its worker trains with one torch thread), so a machine with two
cores runs two, each in its own run directory, both publishing into one results directory (`published_work`
merges them by unit). A stream is the part of a cell that needs nothing from another stream but what is
published:

    calibrate/<task>          the task's range calibration: every other stream of the task waits for it
    <task>/s<seed>/<method>   a method chain: the cell's demonstrations and BC base (each chain trains BC base
                              again in its own run directory: weights are not published, and on one machine the
                              same demonstrations give the same model), the rounds, their evaluations, and on
                              Corrective the signal check
    <task>/s<seed>/rest       BC on the larger demonstration sets (and BC base, when no chain is left to train it)

Lanes take the streams in plan order as they free up; a stream's jobs are its own units that are not published
yet, with what they need (the demonstrations, BC base for a chain).
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from vrdagger.experiment.plan import Job, bc_name
from vrdagger.experiment.presets import ExperimentPreset
from vrdagger.experiment.published_work import Unit, unit_of

POLL_S = 5.0  # how often a lane looks whether its stream ended


@dataclass(frozen=True)
class Stream:
    name: str  # calibrate/drawer | drawer/s1/hil | drawer/s1/rest
    task: str
    seed: int | None
    keys: tuple[str, ...]  # the jobs it runs, in plan order (what they need included)

    @property
    def slug(self) -> str:
        return self.name.replace("/", "-")

    def command(self, preset: str, run_root: Path, results: Path) -> list[str]:
        """The `vrdagger experiment run` of this stream, in its own run directory under `run_root`."""
        return [
            sys.executable,
            "-m",
            "vrdagger.cli",
            "experiment",
            "run",
            "--preset",
            preset,
            "--tasks",
            self.task,
            *(["--seeds", str(self.seed)] if self.seed is not None else []),
            "--only",
            ",".join(self.keys),
            "--run-dir",
            str(run_root / f"{preset}-{self.slug}"),
            "--report-to",
            str(results),
        ]


def _keys(cell: list[Job], *units: str) -> list[str]:
    """The keys of the cell's jobs in the named units (demos, bc<n>, a method), in plan order."""
    return [j.key for j in cell if (unit_of(j.key) or ("",))[0] in units]


def streams_left(preset: ExperimentPreset, jobs: list[Job], published: set[Unit]) -> list[Stream]:
    """The streams of `jobs` (a plan) whose units are not all in `published`, in plan order."""
    base = bc_name(preset.base_demos)
    streams: list[Stream] = []
    for task in dict.fromkeys(j.task for j in jobs):
        if ("calibrate", task, None) not in published and any(j.kind == "calibrate" for j in jobs if j.task == task):
            streams.append(Stream(f"calibrate/{task}", task, None, (f"calibrate/{task}",)))
        for seed in dict.fromkeys(j.seed for j in jobs if j.task == task and j.seed is not None):
            cell = [j for j in jobs if j.task == task and j.seed == seed]
            chains = [m for m in preset.methods if (m, task, seed) not in published and _keys(cell, m)]
            for method in chains:
                keys = _keys(cell, "demos", base, method)
                streams.append(Stream(f"{task}/s{seed}/{method}", task, seed, tuple(keys)))
            models = [
                bc_name(n)
                for n in preset.demo_counts
                if n != preset.base_demos and (bc_name(n), task, seed) not in published
            ]
            if not chains and (base, task, seed) not in published:
                models.insert(0, base)
            if models or (not chains and ("demos", task, seed) not in published):
                keys = _keys(cell, "demos", *models)
                streams.append(Stream(f"{task}/s{seed}/rest", task, seed, tuple(keys)))
    return streams


@dataclass
class _Running:
    stream: Stream
    process: subprocess.Popen
    log: Path
    started: float


def _last_line(log: Path) -> str:
    """The last line the stream's run wrote (its error, when it failed); tqdm's redraws end in carriage returns."""
    text = log.read_text(errors="replace") if log.is_file() else ""
    lines = [line.strip() for line in text.replace("\r", "\n").splitlines() if line.strip()]
    return lines[-1] if lines else "(no output)"


def run_lanes(
    streams: list[Stream],
    lanes: int,
    preset: str,
    run_root: Path,
    results: Path,
    say: Callable[[str], None],
    ended: Callable[[Stream], object] = lambda _: None,
) -> list[Stream]:
    """Run `streams` on `lanes` side-by-side runs (a task's streams start once its calibration is done), saying
    each start and end and calling `ended` with each stream that ended; returns the streams that failed.
    Interrupted (Ctrl-C, SIGTERM), it stops the runs under way (each exits as its own Ctrl-C makes it, its worker
    with it) and raises KeyboardInterrupt."""
    (run_root / "lanes").mkdir(parents=True, exist_ok=True)
    waiting, running, failed = list(streams), [], []
    calibrating = {s.task for s in streams if s.seed is None}
    try:
        while waiting or running:
            for lane in [r for r in running if r.process.poll() is not None]:
                running.remove(lane)
                minutes = (time.monotonic() - lane.started) / 60
                if lane.process.returncode == 0:
                    say(f"{lane.stream.name}: done in {minutes:.1f} min")
                    if lane.stream.seed is None:
                        calibrating.discard(lane.stream.task)
                else:
                    failed.append(lane.stream)
                    say(f"{lane.stream.name}: failed (exit {lane.process.returncode}): {_last_line(lane.log)}")
                ended(lane.stream)
            blocked = {s.task for s in failed if s.seed is None}  # a failed calibration: its task cannot go on
            waiting = [s for s in waiting if s.task not in blocked]
            while len(running) < lanes:
                ready = [s for s in waiting if s.seed is None or s.task not in calibrating]
                if not ready:
                    break
                stream = ready[0]
                waiting.remove(stream)
                log = run_root / "lanes" / f"{preset}-{stream.slug}.log"
                with log.open("a") as out:
                    process = subprocess.Popen(stream.command(preset, run_root, results), stdout=out, stderr=out)
                running.append(_Running(stream, process, log, time.monotonic()))
                say(f"{stream.name}: started ({len(stream.keys)} jobs; log {log})")
            if waiting or running:
                time.sleep(POLL_S)
    except KeyboardInterrupt:
        for lane in running:
            lane.process.terminate()  # the run's SIGTERM handler stops it as Ctrl-C does
        for lane in running:
            lane.process.wait()
            say(f"{lane.stream.name}: stopped (exit {lane.process.returncode})")
        raise
    return failed
