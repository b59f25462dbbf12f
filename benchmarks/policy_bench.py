"""Diffusion-policy benchmark: quality on Valve (state, cpu-small) and speed figures; writes docs/benchmarks/policy.json.

    .venv/bin/python benchmarks/policy_bench.py                  # everything (~15-25 min on 2 cores)
    .venv/bin/python benchmarks/policy_bench.py --skip-quality   # speed figures only (~2 min)
    .venv/bin/python benchmarks/policy_bench.py --checkpoint var/bench/policy/state/policy.pt   # reuse a run

Quality: 50 scripted-expert demonstrations (seeds from --seed), cpu-small state-mode training (seed --seed),
100 Default episodes (seeds 1_000_000 + i); plus the MC-dropout check: mean u_t on the demonstration states vs the
same states with the valve mount moved beyond the training range.
Speed (one thread unless stated, timings are medians of repeated runs in this process): one action chunk with
10 DDIM steps, MC dropout N = 10 batched vs a single pass (and vs 10 sequential passes), scoring an 8 s episode
(160 steps at 20 Hz), training samples/s (1 and 2 threads), evaluation of 256 episodes of 8 s on 2 cores.
The same figures in rgb mode at 96x96 (an untrained cpu-small-rgb policy: speed does not depend on weights).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch
from machine import cpu_model

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "backend"))

from vrdagger.policy.checkpoint import load_policy
from vrdagger.policy.configuration_diffusion import DiffusionConfig
from vrdagger.policy.dataset import EpisodeDataset
from vrdagger.policy.demos import collect_expert_demos
from vrdagger.policy.evaluation import evaluate
from vrdagger.policy.mc_dropout import MCDropoutScorer
from vrdagger.policy.training import build_policy, train

OUT = ROOT / "docs" / "benchmarks" / "policy.json"
EPISODE_STEPS = 160  # 8 s at 20 Hz


def timeit(fn, reps: int, warmup: int = 3) -> dict:
    for _ in range(warmup):
        fn()
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    ts.sort()
    return {"median_ms": 1000 * statistics.median(ts), "min_ms": 1000 * ts[0],
            "p90_ms": 1000 * ts[int(0.9 * (len(ts) - 1))], "reps": reps}


def long_episode(episode: dict, steps: int = EPISODE_STEPS) -> dict:
    """An episode of `steps` steps made by repeating a demonstration's steps (for timing the scorer)."""
    n = len(episode["proprio"])
    idx = np.arange(steps) % n
    return {k: v[idx] for k, v in episode.items()}


def calibration(policy, obs1: dict) -> dict:
    """What this machine's core can do, and what the work costs: single-thread SGEMM rate, the FLOPs of one
    chunk (torch's FlopCounterMode: matrix products and convolutions), and the time scoring an 8 s episode would
    take at that SGEMM rate (N = 10 passes of every step): a floor for this architecture on this core."""
    from torch.utils.flop_counter import FlopCounterMode

    torch.set_num_threads(1)
    a, b = torch.randn(1024, 1024), torch.randn(1024, 1024)
    for _ in range(3):
        a @ b
    start, reps = time.perf_counter(), 20
    for _ in range(reps):
        a @ b
    gflops = 2 * 1024 ** 3 * reps / (time.perf_counter() - start) / 1e9
    counter = FlopCounterMode(display=False)
    with counter:
        policy.predict_action_chunk(obs1, num_steps=10)
    chunk_gflop = counter.get_total_flops() / 1e9
    score_gflop = chunk_gflop * 10 * EPISODE_STEPS
    return {"sgemm_1024_gflops_1_thread": gflops, "cpu": cpu_model(),
            "chunk_10_ddim_gflop": chunk_gflop, "score_8s_episode_gflop": score_gflop,
            "score_8s_episode_s_at_sgemm_rate": score_gflop / gflops}


def speed(policy, episode: dict, train_episodes, config: DiffusionConfig, eval_episodes: int,
          eval_time_limit: float | None) -> dict:
    out: dict = {}
    torch.set_num_threads(1)
    policy.eval()
    keys = policy.obs_keys()
    obs1 = {k: torch.from_numpy(np.repeat(episode[k][:1][None], config.n_obs_steps, axis=1)) for k in keys}
    noise = policy.initial_noise(1, torch.Generator().manual_seed(0))
    out["calibration"] = calibration(policy, obs1)
    out["chunk_10_ddim_steps"] = timeit(lambda: policy.predict_action_chunk(obs1, noise=noise, num_steps=10), 60)
    scorer = MCDropoutScorer(policy, n_passes=10, num_steps=10)
    out["mc_dropout_n10_batched"] = timeit(lambda: scorer.score(obs1), 40)

    def naive():
        with policy.mc_dropout():
            for _ in range(10):
                policy.predict_action_chunk(obs1, noise=noise, num_steps=10)

    out["mc_dropout_n10_sequential"] = timeit(naive, 10)
    single = out["chunk_10_ddim_steps"]["median_ms"]
    out["mc_ratio_batched_vs_single"] = out["mc_dropout_n10_batched"]["median_ms"] / single
    out["mc_ratio_sequential_vs_single"] = out["mc_dropout_n10_sequential"]["median_ms"] / single
    long = long_episode(episode)
    t = time.perf_counter()
    trace = scorer.score_episode(long)
    out["score_8s_episode_s"] = time.perf_counter() - t
    out["score_8s_episode_steps"] = len(trace)
    # training throughput
    ds = EpisodeDataset(train_episodes, config)
    for threads in (1, 2):
        torch.set_num_threads(threads)
        pol = build_policy(config, ds).train()
        opt = torch.optim.AdamW(pol.parameters(), lr=config.lr)
        g = torch.Generator().manual_seed(0)

        def step(pol=pol, opt=opt, g=g):
            ids = torch.randint(0, len(ds), (config.batch_size,), generator=g)
            loss = pol.compute_loss(ds.batch(ids), g)
            opt.zero_grad()
            loss.backward()
            opt.step()

        r = timeit(step, 10 if config.uses_images else 30, warmup=3)
        out[f"train_samples_per_s_{threads}_thread"] = config.batch_size / (r["median_ms"] / 1000)
    out["train_batch_size"] = config.batch_size
    # evaluation, 2 cores
    torch.set_num_threads(2)
    ev = evaluate(policy, "valve", n_episodes=eval_episodes, num_envs=min(256, eval_episodes), nthread=2,
                  time_limit=eval_time_limit)
    r = ev.results["default"]
    out["evaluation"] = {"episodes": eval_episodes, "wall_s": ev.wall_s, "env_steps": r.env_steps,
                         "policy_calls": r.policy_calls, "success_rate": r.success_rate,
                         "time_limit_s": eval_time_limit or 8.0, "threads": 2}
    return out


def quality(args, checkpoint: Path | None) -> tuple[dict, object, list]:
    torch.set_num_threads(2)
    t0 = time.perf_counter()
    demos = collect_expert_demos("valve", 50, seed=args.seed, num_envs=32, nthread=2)
    collect_s = time.perf_counter() - t0
    config = DiffusionConfig.preset("cpu-small", seed=args.seed, **({"epochs": args.epochs} if args.epochs else {}))
    run_dir = ROOT / "var" / "bench" / "policy" / f"state-s{args.seed}"
    if checkpoint is None:
        result = train(config, demos.episodes, run_dir, progress_bar=True, meta={"task": "valve", "seed": args.seed})
        checkpoint, train_info = result.final_checkpoint, {
            "epochs": result.epochs, "steps": result.steps, "wall_s": result.wall_s,
            "samples_per_s": result.samples_per_s, "final_loss": result.loss_history[-1],
            "resumed_from_epoch": result.resumed_from_epoch}
    else:
        train_info = {"checkpoint_reused": str(checkpoint)}
    policy = load_policy(checkpoint)
    ev = evaluate(policy, "valve", n_episodes=100, difficulties=("default", "hard"), num_envs=100, nthread=2)
    # uncertainty on demonstration states vs the mount moved beyond the training range (+-4 cm in y/z)
    scorer = MCDropoutScorer(policy, seed=args.seed)
    layout = policy.shapes.object_dim
    assert layout == 11  # rotation, angle, velocity, goal, mount_pos (3), mount_quat (4)
    in_u, out_u = [], []
    for ep in demos.episodes[:20]:
        in_u.append(scorer.score_episode(ep).mean())
        moved = dict(ep)
        obj = ep["object"].copy()
        obj[:, 5] += 0.15  # mount y + 15 cm
        obj[:, 6] += 0.10  # mount z + 10 cm
        moved["object"] = obj
        out_u.append(scorer.score_episode(moved).mean())
    summary = ev.summary()["difficulties"]
    return {
        "task": "valve", "obs_mode": "state", "preset": "cpu-small", "seed": args.seed,
        "demonstrations": {"n": len(demos.episodes), "seeds": [demos.seeds[0], demos.seeds[-1]],
                           "attempts": demos.attempts, "steps": int(sum(len(e["action"]) for e in demos.episodes)),
                           "collect_s": collect_s},
        "training": train_info, "checkpoint": str(checkpoint),
        "evaluation": {"episodes_per_difficulty": 100, "seeds": "1000000 + i", **summary},
        "default_success_rate": summary["default"]["success_rate"],
        "acceptance_default_success_ge_0_6": summary["default"]["success_rate"] >= 0.6,
        "uncertainty_ood": {"mean_u_demo_states": float(np.mean(in_u)),
                            "mean_u_mount_moved_15cm_y_10cm_z": float(np.mean(out_u)),
                            "ratio": float(np.mean(out_u) / np.mean(in_u)), "episodes": len(in_u)},
    }, policy, demos.episodes


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--epochs", type=int, default=None)
    parser.add_argument("--skip-quality", action="store_true")
    parser.add_argument("--skip-rgb", action="store_true")
    parser.add_argument("--checkpoint", type=Path, default=None)
    parser.add_argument("--rgb-eval-episodes", type=int, default=16)
    args = parser.parse_args()
    report: dict = {"machine": {"cpus": os.cpu_count(), "cpu": cpu_model(), "platform": platform.platform(),
                                "torch": torch.__version__,
                                "load_average_at_start": os.getloadavg()},
                    "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    previous = json.loads(OUT.read_text()) if OUT.exists() else {}
    if args.skip_quality:
        report["quality_state_valve"] = previous.get("quality_state_valve")
        demos = collect_expert_demos("valve", 50, seed=args.seed, num_envs=32, nthread=2).episodes
        ckpt = args.checkpoint or (Path(report["quality_state_valve"]["checkpoint"])
                                   if report["quality_state_valve"] else None)
        policy = load_policy(ckpt) if ckpt and Path(ckpt).exists() else None
        if policy is None:
            ds = EpisodeDataset(demos, DiffusionConfig.preset("cpu-small"))
            policy = build_policy(DiffusionConfig.preset("cpu-small"), ds)
    else:
        report["quality_state_valve"], policy, demos = quality(args, args.checkpoint)
        print(json.dumps(report["quality_state_valve"], indent=1))
    if previous.get("speed_state_cpu_small"):  # kept for comparison: machines (and code) differ between runs
        report["speed_state_cpu_small_previous_run"] = {"date": previous.get("date"),
                                                        "machine": previous.get("machine"),
                                                        **previous["speed_state_cpu_small"]}
    state_cfg = DiffusionConfig.preset("cpu-small")
    report["speed_state_cpu_small"] = speed(policy, demos[0], demos, state_cfg, 256, None)
    print(json.dumps(report["speed_state_cpu_small"], indent=1))
    if args.skip_rgb:
        report["speed_rgb96_cpu_small"] = previous.get("speed_rgb96_cpu_small")
    else:
        rgb_cfg = DiffusionConfig.preset("cpu-small-rgb")
        rgb_demos = collect_expert_demos("valve", 4, seed=args.seed, cameras=("wrist", "external"),
                                         image_size=(96, 96)).episodes
        ds = EpisodeDataset(rgb_demos, rgb_cfg)
        rgb_policy = build_policy(rgb_cfg, ds)
        rgb = speed(rgb_policy, rgb_demos[0], rgb_demos, rgb_cfg, args.rgb_eval_episodes, None)
        per_episode = rgb["evaluation"]["wall_s"] / args.rgb_eval_episodes
        rgb["evaluation"]["note"] = (f"untrained policy (runs every episode to the 8 s limit); measured on "
                                     f"{args.rgb_eval_episodes} episodes, 256 extrapolated linearly")
        rgb["evaluation"]["wall_s_256_extrapolated"] = per_episode * 256
        rgb["image_size"] = [96, 96]
        rgb["cameras"] = ["external", "wrist"]
        report["speed_rgb96_cpu_small"] = rgb
        print(json.dumps(rgb, indent=1))
    s = report["speed_state_cpu_small"]
    report["acceptance"] = {
        "chunk_10_ddim_le_30ms": s["chunk_10_ddim_steps"]["median_ms"] <= 30,
        "mc_batched_le_3x_single": s["mc_ratio_batched_vs_single"] <= 3,
        "score_8s_episode_le_10s": s["score_8s_episode_s"] <= 10,
        "default_success_ge_60pct": (report["quality_state_valve"] or {}).get("acceptance_default_success_ge_0_6"),
    }
    report["runs"] = {"quality": "this run" if not args.skip_quality else "previous run (kept)",
                      "rgb": "this run" if not args.skip_rgb else "previous run (kept)"}
    report["gpu_paper_preset_train_step"] = "not measured: no GPU machine was lent to this task"
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
