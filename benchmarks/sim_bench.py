"""Simulation benchmark: expert success over seeds, env step throughput (with and without cameras), batching.

    .venv/bin/python benchmarks/sim_bench.py            # full: 100 seeds per task and difficulty (make bench)
    .venv/bin/python benchmarks/sim_bench.py --quick    # 10 seeds, shorter timings (a smoke run, not CI)

Writes docs/benchmarks/sim.json. Every number is measured in this one run on this machine; timings are ratios
(real-time factors, speed-ups) and percentiles, never thresholds checked in unit tests.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "backend"))

from vrdagger.operators.experts import make_expert
from vrdagger.sim.batched import BatchedEnv, ExpertPolicy, rollout
from vrdagger.sim.env import VRDaggerEnv

TASKS = ("pan", "drawer", "valve")
TARGETS = {"default": 0.95, "hard": 0.85}


def percentiles(x) -> dict[str, float | None]:
    x = np.asarray([v for v in x if np.isfinite(v)])
    if not len(x):
        return {"p50": None, "p90": None, "mean": None}
    return {"p50": float(np.percentile(x, 50)), "p90": float(np.percentile(x, 90)), "mean": float(x.mean())}


def expert_success(task: str, difficulty: str, seeds: list[int], nthread: int) -> dict:
    env = BatchedEnv(task, num_envs=len(seeds), nthread=nthread)
    policy = ExpertPolicy(env, lambda s: make_expert(env, seed=s))
    policy.reset(seeds)
    res = rollout(env, policy, seeds, difficulty)
    return {
        "episodes": len(seeds),
        "seeds": [int(seeds[0]), int(seeds[-1])],
        "success_rate": res.success_rate,
        "subtask_rate": res.subtask_rate,
        "target": TARGETS[difficulty],
        "meets_target": res.success_rate >= TARGETS[difficulty],
        "completion_time_s": percentiles(res.completion_time),
        "failed_seeds": [int(s) for s, ok in zip(seeds, res.success, strict=True) if not ok],
        "wall_s": res.wall_time,
    }


def expert_via_retargeter(task: str, difficulty: str, seeds: list[int]) -> dict | None:
    """The synthetic-operator path: expert command -> 25 WebXR keypoints of the parametric human hand ->
    retargeter (paper Eq. 1) -> absolute-mode action. None when the retargeter is not installed."""
    try:
        from vrdagger.operators.experts.base import expert_keypoints
        from vrdagger.retarget.retargeter import Retargeter
    except ImportError:
        return None
    env = VRDaggerEnv(task)
    ok, sub, times, wrist_err = [], [], [], []
    t0 = time.perf_counter()
    for seed in seeds:
        obs, _ = env.reset(seed=seed, difficulty=difficulty)
        expert, retargeter = make_expert(env, seed=seed), Retargeter(env.embodiment)
        while True:
            expert.act(obs)
            res = retargeter.solve(expert_keypoints(expert)[:, :3], timestamp=env.time)
            wrist_err.append(float(np.linalg.norm(res.trans - expert.wrist_command[0])))
            obs, _, terminated, truncated, info = env.step(
                env.layout.pack(res.q, res.trans, res.rot), wrist_mode="absolute"
            )
            if terminated or truncated:
                break
        ok.append(info["success"])
        sub.append(info["subtask_success"])
        times.append(info["completion_time"] if info["success"] else float("nan"))
    rate = float(np.mean(ok))
    return {
        "episodes": len(seeds),
        "success_rate": rate,
        "subtask_rate": float(np.mean(sub)),
        "target": TARGETS[difficulty],
        "meets_target": rate >= TARGETS[difficulty],
        "completion_time_s": percentiles(times),
        "failed_seeds": [int(s) for s, good in zip(seeds, ok, strict=True) if not good],
        "retargeted_wrist_error_m": percentiles(wrist_err),
        "wall_s": time.perf_counter() - t0,
    }


def step_rate(task: str, cameras: tuple[str, ...], steps: int) -> dict:
    """Real-time factor of env.step alone (expert actions precomputed by a recorded expert run)."""
    env = VRDaggerEnv(task, cameras=cameras, image_size=(96, 96), terminate_on_success=False)
    obs, _ = env.reset(seed=0)
    expert = make_expert(env, seed=0)
    actions, states = [], []
    for _ in range(steps):
        a = expert.act(obs)
        actions.append(a)
        states.append(env.get_state())
        obs, *_ = env.step(a)
        if env.step_count >= env.max_steps:
            obs, _ = env.reset(seed=env.step_count)
    walls = []
    for _ in range(3):  # three passes over the same recorded steps: the median is robust to a busy machine
        env.set_state(states[0])
        t0 = time.perf_counter()
        for a, s in zip(actions, states, strict=True):
            if env.step_count >= env.max_steps:
                env.set_state(s)
            env.step(a)
        walls.append(time.perf_counter() - t0)
    env.close()
    sim = steps * env.control_dt
    wall = float(np.median(walls))
    return {
        "control_steps": steps,
        "passes": 3,
        "wall_s_median": wall,
        "real_time_factor": sim / wall,
        "real_time_factor_best": sim / min(walls),
        "env_steps_per_s": steps / wall,
        "physics_steps_per_s": steps * env.n_substeps / wall,
    }


def _cpu_busy_seconds() -> float:
    """Machine-wide busy CPU seconds so far (all cores), from /proc/stat; NaN where unavailable."""
    try:
        fields = [float(v) for v in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    except OSError:
        return float("nan")
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0.0)
    return (sum(fields) - idle) / os.sysconf("SC_CLK_TCK")


def batched_rates(task: str, num_envs: int, steps: int, repeats: int = 3) -> dict:
    """env-steps/s of `num_envs` batched envs on 1 and on 2 threads, measured alternately `repeats` times."""
    envs = {
        n: BatchedEnv(task, num_envs=num_envs, nthread=n, terminate_on_success=False, time_limit=1e9) for n in (1, 2)
    }
    rates: dict[int, list[float]] = {1: [], 2: []}
    others: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(repeats):
        for n, env in envs.items():
            env.reset(list(range(num_envs)))
            busy0, own0, wall0 = _cpu_busy_seconds(), time.process_time(), time.perf_counter()
            q = np.tile(env.embodiment.default_pose, (num_envs, 1))
            act = env.layout.pack(q, np.zeros((num_envs, 3)), np.tile(np.eye(3), (num_envs, 1, 1)))
            t0 = time.perf_counter()
            for k in range(steps):  # one batched 'policy call' per step: a vectorised finger wave
                act[:, : env.layout.n_joints] = q + 0.3 * (1 + np.sin(0.2 * k))
                env.step(act)
            rates[n].append(num_envs * steps / (time.perf_counter() - t0))
            wall = time.perf_counter() - wall0
            others[n].append((_cpu_busy_seconds() - busy0 - (time.process_time() - own0)) / wall)
    one, two = float(np.median(rates[1])), float(np.median(rates[2]))
    return {
        "task": task,
        "num_envs": num_envs,
        "control_steps": steps,
        "repeats": repeats,
        "one_thread_env_steps_per_s": one,
        "two_threads_env_steps_per_s": two,
        "speedup_2_vs_1_thread": two / one,
        "meets_1_6x": two / one >= 1.6,
        "samples": {"1": rates[1], "2": rates[2]},
        # cores kept busy by other processes while we measured: with 2 cores, a value near 1 or above
        # leaves no second core for the batch's second thread, and the speed-up cannot show
        "other_processes_cores": {"1": float(np.median(others[1])), "2": float(np.median(others[2]))},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10 seeds and short timings")
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks" / "sim.json"))
    args = ap.parse_args()
    n_seeds = 10 if args.quick else 100
    steps = 200 if args.quick else 800
    seeds = list(range(n_seeds))
    t_start = time.time()
    out: dict = {
        "benchmark": "sim",
        "mode": "quick" if args.quick else "full",
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "mujoco": mujoco.__version__,
            "load_average_start": list(os.getloadavg()),
        },
        "settings": {
            "physics_dt_s": 0.002,
            "control_hz": 20,
            "time_limit_s": 8.0,
            "embodiment": "xhand_right",
            "camera_px": [96, 96],
        },
        "expert": {},
        "expert_via_retargeter": {},
        "step": {},
        "batched": {},
    }
    for task in TASKS:
        for difficulty in ("default", "hard"):
            r = expert_success(task, difficulty, seeds, nthread=2)
            out["expert"][f"{task}/{difficulty}"] = r
            print(
                f"expert {task}/{difficulty}: {r['success_rate']:.2f} success, {r['subtask_rate']:.2f} subtask,"
                f" p50 {r['completion_time_s']['p50']} s",
                flush=True,
            )
            k = expert_via_retargeter(task, difficulty, seeds)
            if k is not None:
                out["expert_via_retargeter"][f"{task}/{difficulty}"] = k
                print(f"  via keypoints + retargeter: {k['success_rate']:.2f} success", flush=True)
    for task in TASKS:
        plain = step_rate(task, (), steps)
        cams = step_rate(task, ("wrist", "external"), max(steps // 4, 50))
        out["step"][task] = {
            "no_cameras": plain,
            "two_cameras_96px": cams,
            "meets_40x": plain["real_time_factor"] >= 40,
            "meets_10x": cams["real_time_factor"] >= 10,
        }
        print(
            f"step {task}: {plain['real_time_factor']:.1f}x real time, with 2 cameras {cams['real_time_factor']:.1f}x",
            flush=True,
        )
    b = out["batched"] = batched_rates("drawer", 64, 20 if args.quick else 60)
    single = out["step"]["drawer"]["no_cameras"]["env_steps_per_s"]
    b["single_env_env_steps_per_s"] = single
    print(
        f"batched 64 envs: {b['one_thread_env_steps_per_s']:.0f} env-steps/s on 1 thread, "
        f"{b['two_threads_env_steps_per_s']:.0f} on 2 ({b['speedup_2_vs_1_thread']:.2f}x); single env "
        f"{single:.0f}",
        flush=True,
    )
    out["machine"]["load_average_end"] = list(os.getloadavg())
    out["wall_s"] = time.time() - t_start
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
