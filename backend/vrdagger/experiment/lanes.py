"""What is left of an experiment, split into streams that run side by side (`vrdagger experiment lanes`).

One `vrdagger experiment run` uses about one core (its worker trains with one torch thread), so a machine with two
cores runs two, each in its own run directory, both publishing into one results directory (`published_work`
merges them by unit). A stream is the part of a cell that needs nothing from another stream but what is
published (and a sibling chain's BC base, below):

    calibrate/<task>          the task's range calibration: every other stream of the task waits for it
    <task>/s<seed>/<method>   a method chain: the cell's demonstrations and BC base (weights are not published:
                              the chain rolls it out, so BC base is trained on this machine, once for the cell's
                              chains, below), the rounds, their evaluations, and on Corrective the signal check
    <task>/s<seed>/rest       BC on the larger demonstration sets (and BC base, when no chain is left to train it)

Lanes take the streams in plan order as they free up; a stream's jobs are its own units that are not published
yet, with what they need (the demonstrations, BC base for a chain). A cell's chains train BC base once: while one
of them trains it, the others wait (a lane takes the next ready stream meanwhile), then borrow it, its results
copied into their run directories with the checkpoint path of the run that trained it (one machine, one
directory tree; the same model they would have trained: same demonstrations, one thread).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from vrdagger.experiment.plan import Job, bc_name
from vrdagger.experiment.presets import ExperimentPreset
from vrdagger.experiment.published_work import Unit, unit_of
from vrdagger.experiment.run_state import RunDir

POLL_S = 5.0  # how often a lane looks whether its stream ended


@dataclass(frozen=True)
class Stream:
    name: str  # calibrate/drawer | drawer/s1/hil | drawer/s1/rest
    task: str
    seed: int | None
    keys: tuple[str, ...]  # the jobs it runs, in plan order (what they need included)
    base: tuple[str, ...] = ()  # those that train and evaluate the cell's BC base (a chain's, or rest's alone)

    @property
    def slug(self) -> str:
        return self.name.replace("/", "-")

    def run_dir(self, preset: str, run_root: Path) -> Path:
        return run_root / f"{preset}-{self.slug}"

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
            str(self.run_dir(preset, run_root)),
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
            base_keys = tuple(_keys(cell, base))
            for method in chains:
                keys = _keys(cell, "demos", base, method)
                streams.append(Stream(f"{task}/s{seed}/{method}", task, seed, tuple(keys), base_keys))
            models = [
                bc_name(n)
                for n in preset.demo_counts
                if n != preset.base_demos and (bc_name(n), task, seed) not in published
            ]
            if not chains and (base, task, seed) not in published:
                models.insert(0, base)
            if models or (not chains and ("demos", task, seed) not in published):
                keys = _keys(cell, "demos", *models)
                own_base = base_keys if base in models else ()
                streams.append(Stream(f"{task}/s{seed}/rest", task, seed, tuple(keys), own_base))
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


def _trained_base(stream: Stream, started: list[Stream], preset: str, run_root: Path) -> RunDir | None:
    """A run of this lanes (its own included) that holds the stream's BC base trained and evaluated, if one does."""
    for other in [stream, *started]:
        run = RunDir(other.run_dir(preset, run_root))
        if other.base == stream.base and all(run.result(key) is not None for key in stream.base):
            return run
    return None


def _borrow(keys: tuple[str, ...], source: RunDir, target: RunDir) -> None:
    """The results of `keys` copied from `source` (their checkpoint paths point into it) where `target` lacks them."""
    for key in keys:
        if target.result(key) is None:
            target.result_path(key).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source.result_path(key), target.result_path(key))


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
    waiting, running, failed, started = list(streams), [], [], []
    calibrating = {s.task for s in streams if s.seed is None}

    def waits_for_base(stream: Stream) -> bool:  # a sibling is training the BC base this stream would train
        if not stream.base or not any(r.stream.base == stream.base for r in running):
            return False
        return _trained_base(stream, started, preset, run_root) is None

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
                ready = [s for s in waiting if (s.seed is None or s.task not in calibrating) and not waits_for_base(s)]
                if not ready:
                    break
                stream = ready[0]
                waiting.remove(stream)
                source = _trained_base(stream, started, preset, run_root) if stream.base else None
                target = RunDir(stream.run_dir(preset, run_root))
                if source is not None and source.root != target.root:
                    _borrow(stream.base, source, target)
                    say(f"{stream.name}: BC base borrowed from {source.root.name}")
                started.append(stream)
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
