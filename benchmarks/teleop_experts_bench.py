"""Scripted experts through human keypoints and the retargeter: do they still solve the tasks?

Each episode runs a live session actor (`vrdagger.live.keypoint_driver.KeypointDriver`) the way a headset
drives it: the task's scripted expert (`vrdagger.operators.experts`) decides from the simulated state, its
command becomes the 25 WebXR joints of the parametric human hand (`vrdagger.operators.human_hand`, human
proportions, scaled by `--hand-scale` and calibrated once from an open hand), those go as HAND_FRAME bytes
through the actor: decode -> plausibility -> calibration -> retarget (Eq. 1) -> env.step (absolute wrist).
The baseline is the same expert acting on the environment directly (delta actions) at the same control rate,
so a gap between the two is the keypoint/retargeting path's doing. Targets (the simulation issue's): success
>= 95 % on Default and >= 85 % on Hard per task.

Writes docs/benchmarks/teleop_experts.json.

    .venv/bin/python benchmarks/teleop_experts_bench.py [--seeds 100] [--jobs 2] [--tasks valve,drawer,pan]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "benchmarks" / "teleop_experts.json"
TARGETS = {"default": 0.95, "hard": 0.85}
EMBODIMENT = "xhand_right"


def through_keypoints(
    task: str, difficulty: str, seeds: list[int], control_hz: float, time_limit: float, hand_scale: float
) -> list[dict]:
    from vrdagger.live.config import LiveConfig
    from vrdagger.live.keypoint_driver import KeypointDriver
    from vrdagger.operators.experts import make_expert
    from vrdagger.operators.experts.postures import posture
    from vrdagger.operators.human_hand import HumanHandModel, keypoints_for_command

    hand = HumanHandModel(scale=hand_scale)
    driver = KeypointDriver(
        LiveConfig(
            task=task,
            embodiment=EMBODIMENT,
            difficulty=difficulty,
            seed=seeds[0],
            control_hz=control_hz,
            time_limit=time_limit,
            record=False,
        ),
        controller_factory=lambda env, seed: make_expert(env, seed=seed),
        keypoints=lambda q, p, rot: keypoints_for_command(EMBODIMENT, q, p, rot, hand),
        open_hand_q=posture(EMBODIMENT, "open"),
    )
    try:
        return [{**driver.run_episode(seed).to_dict(), "hand_scale_calibrated": driver.hand_scale} for seed in seeds]
    finally:
        driver.close()


def direct(task: str, difficulty: str, seeds: list[int], control_hz: float, time_limit: float) -> list[dict]:
    from vrdagger.operators.experts import make_expert
    from vrdagger.sim.env import VRDaggerEnv

    env = VRDaggerEnv(task, EMBODIMENT, control_hz=control_hz, time_limit=time_limit)
    out = []
    for seed in seeds:
        start = time.perf_counter()
        obs, info = env.reset(seed=seed, difficulty=difficulty)
        expert = make_expert(env, seed=seed)
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = env.step(expert.act(obs))
        out.append(
            {
                "seed": seed,
                "success": bool(info["success"]),
                "subtask_success": bool(info["subtask_success"]),
                "completion_time": info["completion_time"],
                "wall_s": time.perf_counter() - start,
            }
        )
    env.close()
    return out


def _job(args: tuple) -> tuple[str, str, str, list[dict]]:
    path, task, difficulty, seeds, control_hz, time_limit, hand_scale = args
    if path == "keypoints":
        rows = through_keypoints(task, difficulty, seeds, control_hz, time_limit, hand_scale)
    else:
        rows = direct(task, difficulty, seeds, control_hz, time_limit)
    return path, task, difficulty, rows


def summarise(rows: list[dict], target: float) -> dict:
    rows = sorted(rows, key=lambda r: r["seed"])
    success = np.array([r["success"] for r in rows])
    times = [r["completion_time"] for r in rows if r["completion_time"] is not None]
    entry = {
        "episodes": len(rows),
        "success_rate": float(success.mean()),
        "subtask_rate": float(np.mean([r["subtask_success"] for r in rows])),
        "target": target,
        "meets_target": bool(success.mean() >= target),
        "failed_seeds": [r["seed"] for r in rows if not r["success"]],
        "completion_time_s": {"p50": float(np.percentile(times, 50)), "mean": float(np.mean(times))} if times else None,
        "wall_s_per_episode": float(np.mean([r["wall_s"] for r in rows])),
    }
    if rows and "alignment_error_mean" in rows[0]:
        errors = [r["alignment_error_mean"] for r in rows if np.isfinite(r["alignment_error_mean"])]
        entry["alignment_error_m_mean"] = float(np.mean(errors)) if errors else None
        entry["aligned_fraction_mean"] = float(np.mean([r["aligned_fraction"] for r in rows]))
        entry["hand_scale_calibrated"] = rows[0]["hand_scale_calibrated"]
    return entry


def main() -> None:
    from vrdagger.operators.experts import EXPERTS

    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=100, help="seeds 0 .. N-1 per task and difficulty")
    parser.add_argument("--tasks", default=",".join(EXPERTS), help="comma-separated tasks with a scripted expert")
    parser.add_argument("--difficulties", default="default,hard")
    parser.add_argument("--control-hz", type=float, default=50.0, help="the live session's control rate")
    parser.add_argument("--time-limit", type=float, default=8.0, help="episode time limit (s), the paper's 8 s")
    parser.add_argument("--hand-scale", type=float, default=1.1, help="operator hand size vs the model's adult hand")
    parser.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--no-baseline", action="store_true", help="skip the direct (no keypoints) baseline")
    args = parser.parse_args()
    tasks = [t for t in args.tasks.split(",") if t]
    unknown = [t for t in tasks if t not in EXPERTS]
    if unknown:
        parser.error(f"no scripted expert for {unknown}; experts exist for {sorted(EXPERTS)}")
    difficulties = args.difficulties.split(",")
    seeds = list(range(args.seeds))
    chunks = [seeds[i :: args.jobs] for i in range(args.jobs) if seeds[i :: args.jobs]]
    paths = ["keypoints"] + ([] if args.no_baseline else ["direct"])
    jobs = [
        (path, task, diff, chunk, args.control_hz, args.time_limit, args.hand_scale)
        for path in paths
        for task in tasks
        for diff in difficulties
        for chunk in chunks
    ]
    start = time.perf_counter()
    load_start = os.getloadavg()
    results: dict[tuple[str, str, str], list[dict]] = {}
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for path, task, diff, rows in pool.map(_job, jobs):
            results.setdefault((path, task, diff), []).extend(rows)
            print(f"{path} {task}/{diff}: {len(results[(path, task, diff)])} episodes", file=sys.stderr)
    out = {
        "benchmark": "teleop_experts",
        "embodiment": EMBODIMENT,
        "seeds": [0, args.seeds - 1],
        "control_hz": args.control_hz,
        "time_limit_s": args.time_limit,
        "hand_scale": args.hand_scale,
        "path": "expert -> human keypoints (25 WebXR joints) -> HAND_FRAME -> LiveSessionActor: calibrate -> "
        "retarget -> env.step (absolute wrist)",
        "machine": {"cpus": os.cpu_count(), "jobs": args.jobs, "loadavg_at_start": load_start},
        "results": {},
    }
    for task in tasks:
        for diff in difficulties:
            key = f"{task}/{diff}"
            entry = {"through_keypoints": summarise(results[("keypoints", task, diff)], TARGETS[diff])}
            if ("direct", task, diff) in results:
                entry["direct_expert"] = summarise(results[("direct", task, diff)], TARGETS[diff])
            out["results"][key] = entry
    out["all_targets_met"] = all(e["through_keypoints"]["meets_target"] for e in out["results"].values())
    out["machine"]["loadavg_at_end"] = os.getloadavg()
    out["wall_s"] = time.perf_counter() - start
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    for key, entry in out["results"].items():
        line = f"{key:16s} keypoints {entry['through_keypoints']['success_rate']:.2f}"
        if "direct_expert" in entry:
            line += f"  direct {entry['direct_expert']['success_rate']:.2f}"
        print(line, file=sys.stderr)


if __name__ == "__main__":
    main()
