"""Dataset benchmark: the episode store's own cost of recording, and export times.

    .venv/bin/python benchmarks/data_bench.py            # full (make bench)
    .venv/bin/python benchmarks/data_bench.py --quick    # fewer episodes (a smoke run)

Recording: 30 Hz control with two 96x96 RGB cameras, hand keypoints, a hand-sized MuJoCo state; frames are made
before the clock starts (rendering excluded), so what is measured is the recorder and the store: CPU seconds
(all threads of this process, zarr's included) per second of recorded episode = the fraction of one core.
Export: 100 episodes of 8 s (240 steps, two cameras) to each format.

Writes docs/benchmarks/data.json. Every number is measured in this one run on this machine.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "backend"))

from vrdagger.data.database import Database
from vrdagger.data.episode_meta import EpisodeMeta
from vrdagger.data.episodes import ExportFilter
from vrdagger.data.exports import export
from vrdagger.data.migrate import upgrade
from vrdagger.data.recorder import EpisodeRecorder
from vrdagger.data.step_record import StepRecord
from vrdagger.data.store import EpisodeStore

HZ = 30.0
SIZE = 96
STATE_SIZE = 120  # about the mjSTATE_INTEGRATION size of the 24-body hand scene
TARGET_CORE_FRACTION = 0.10
TARGET_EXPORT_S = 60.0


def cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def percentiles(values) -> dict[str, float]:
    values = np.asarray(values, dtype=np.float64)
    return {
        "p50": float(np.percentile(values, 50)),
        "p95": float(np.percentile(values, 95)),
        "p99": float(np.percentile(values, 99)),
        "max": float(values.max()),
        "mean": float(values.mean()),
    }


def frames(n: int, seed: int, noise: bool) -> np.ndarray:
    """Camera-like frames: smooth shading that moves, plus sensor-like noise (or pure noise: the worst case)."""
    rng = np.random.default_rng(seed)
    if noise:
        return rng.integers(0, 256, (n, SIZE, SIZE, 3), dtype=np.uint8)
    y, x = np.mgrid[0:SIZE, 0:SIZE].astype(np.float32)
    out = np.empty((n, SIZE, SIZE, 3), np.uint8)
    for k in range(n):
        base = np.stack(
            [
                128 + 90 * np.sin((x + 2 * k) / 9 + seed),
                128 + 90 * np.cos((y - k) / 13),
                100 + 50 * np.sin((x + y + k) / 17),
            ],
            axis=-1,
        )
        out[k] = np.clip(base + rng.normal(0, 4, base.shape), 0, 255)
    return out


def meta(kind: str = "demo") -> EpisodeMeta:
    return EpisodeMeta(
        kind=kind,
        task_id=None,
        control_hz=HZ,
        sim_state_spec=8191,
        sim_signature="bench",
        joint_names=[f"j{i}" for i in range(12)],
        cameras={"wrist": (SIZE, SIZE), "external": (SIZE, SIZE)},
    )


def make_steps(n_steps: int, wrist: np.ndarray, external: np.ndarray, rng) -> list[StepRecord]:
    states = rng.standard_normal((n_steps, STATE_SIZE))
    keypoints = rng.standard_normal((n_steps, 25, 7)).astype(np.float32)
    proprio = rng.standard_normal((n_steps, 21)).astype(np.float32)
    targets = rng.standard_normal((n_steps, 12)).astype(np.float32)
    ee = rng.standard_normal((n_steps, 9)).astype(np.float32)
    return [
        StepRecord(
            sim_time=k / HZ,
            proprio=proprio[k],
            joint_targets=targets[k],
            ee_delta=ee[k],
            sim_state=states[k],
            keypoints=keypoints[k],
            mode="human",
            alignment_error=0.01,
            cameras={"wrist": wrist[k % len(wrist)], "external": external[k % len(external)]},
        )
        for k in range(n_steps)
    ]


def record_episode(
    store,
    database,
    steps: list[StepRecord],
    rng,
    timings: list | None = None,
    kind: str = "demo",
    background: bool = True,
) -> dict:
    """Record one episode from prepared steps. CPU is the whole process's (every thread, the background chunk
    writer included) from the first append until every chunk is on disk; finish (fsync, rename, commit) is
    measured on its own."""
    clock = [0.0]
    recorder = EpisodeRecorder(store, database, meta(kind), clock=lambda: clock[0], background_writes=background)
    recorder.add_segment("human", "demo")
    c0 = cpu_seconds()
    for k, step in enumerate(steps):
        clock[0] = k / HZ
        w0 = time.perf_counter()
        recorder.append(step)
        if timings is not None:
            timings.append(time.perf_counter() - w0)
    recorder.writer.flush(wait=True)
    cpu = cpu_seconds() - c0
    c1, w1 = cpu_seconds(), time.perf_counter()
    recorder.finish(success=bool(rng.integers(0, 2)), completion_time_s=len(steps) / HZ)
    return {
        "id": recorder.id,
        "cpu_s": cpu,
        "finish_cpu_s": cpu_seconds() - c1,
        "finish_wall_s": time.perf_counter() - w1,
    }


def bench_recording(work: Path, seconds: float, noise: bool, background: bool = True) -> dict:
    name = f"rec-{int(noise)}-{int(background)}"
    store = EpisodeStore(work / name)
    url = f"sqlite:///{work / f'{name}.db'}"
    upgrade(url)
    database = Database(url)
    n = int(seconds * HZ)
    wrist, external = frames(min(n, 300), 1, noise), frames(min(n, 300), 2, noise)
    steps = make_steps(n, wrist, external, np.random.default_rng(0))
    timings: list[float] = []
    result = record_episode(store, database, steps, np.random.default_rng(0), timings, background=background)
    size = store.open(result["id"]).size_bytes()
    database.dispose()
    fraction = result["cpu_s"] / (n / HZ)
    return {
        "frames": "uniform noise (incompressible, worst case)" if noise else "smooth shading + sensor noise",
        "chunk_writes": "background thread" if background else "in the append call",
        "episode_seconds": seconds,
        "steps": n,
        "cpu_seconds": result["cpu_s"],
        "core_fraction": fraction,
        "append_ms": {k: v * 1000 for k, v in percentiles(timings).items()},
        "finish_ms": result["finish_wall_s"] * 1000,
        "finish_cpu_ms": result["finish_cpu_s"] * 1000,
        "bytes_per_second_of_episode": size / seconds,
        "meets_target": fraction <= TARGET_CORE_FRACTION,
    }


def bench_export(work: Path, n_episodes: int, seconds: float) -> dict:
    store = EpisodeStore(work / "export")
    url = f"sqlite:///{work / 'export.db'}"
    upgrade(url)
    database = Database(url)
    n = int(seconds * HZ)
    wrist, external = frames(n, 3, False), frames(n, 4, False)
    rng = np.random.default_rng(1)
    t0 = time.perf_counter()
    for k in range(n_episodes):
        record_episode(store, database, make_steps(n, np.roll(wrist, k, axis=0), external, rng), rng)
    record_s = time.perf_counter() - t0
    results = {
        "episodes": n_episodes,
        "episode_seconds": seconds,
        "steps": n_episodes * n,
        "recording_wall_s": record_s,
    }
    for format in ("lerobot", "diffusion_zarr", "robomimic"):
        out = work / f"out-{format}"
        c0, w0 = cpu_seconds(), time.perf_counter()
        path = export(store, database, format, ExportFilter(), out, name="bench")
        wall = time.perf_counter() - w0
        size = sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) if path.is_dir() else path.stat().st_size
        results[format] = {
            "wall_s": wall,
            "cpu_s": cpu_seconds() - c0,
            "bytes": size,
            "frames_per_s": n_episodes * n / wall,
            "meets_target": wall <= TARGET_EXPORT_S,
        }
        shutil.rmtree(out, ignore_errors=True)
    database.dispose()
    return results


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "benchmarks" / "data.json")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="vrdagger-data-bench-"))
    try:
        recording = [
            bench_recording(work, 20.0 if args.quick else 120.0, noise=False),
            bench_recording(work, 10.0 if args.quick else 60.0, noise=True),
            bench_recording(work, 10.0 if args.quick else 60.0, noise=False, background=False),
        ]
        exporting = bench_export(work, 10 if args.quick else 100, 8.0)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    report = {
        "benchmark": "data",
        "quick": args.quick,
        "when": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version()},
        "targets": {"recording_core_fraction_max": TARGET_CORE_FRACTION, "export_100x8s_wall_s_max": TARGET_EXPORT_S},
        "recording_30hz_two_96px_cameras": recording,
        "export": exporting,
    }
    report["all_targets_met"] = all(r["meets_target"] for r in recording) and all(
        exporting[f]["meets_target"] for f in ("lerobot", "diffusion_zarr", "robomimic")
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2))
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
