"""Diffusion-policy benchmark: quality on Valve (state, cpu-small) and speed figures; writes docs/benchmarks/policy.json.

    .venv/bin/python benchmarks/policy_bench.py                  # everything (expect roughly 15-25 min on 2 cores)
    .venv/bin/python benchmarks/policy_bench.py --skip-quality   # speed figures only (expect roughly 2 min)
    .venv/bin/python benchmarks/policy_bench.py --checkpoint var/bench/policy/state/policy.pt   # reuse a run
    .venv/bin/python benchmarks/policy_bench.py --plot-only      # redraw docs/benchmarks/policy.png
    .venv/bin/python benchmarks/policy_bench.py --seed-sweep 1,2 # quality for more seeds (expect roughly 8 min each)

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

from vrdagger.policy.checkpoint import load_checkpoint, load_policy
from vrdagger.policy.configuration_diffusion import DiffusionConfig
from vrdagger.policy.dataset import EpisodeDataset
from vrdagger.policy.demos import collect_expert_demos
from vrdagger.policy.evaluation import EvaluationOptions, evaluate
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
    return {
        "median_ms": 1000 * statistics.median(ts),
        "min_ms": 1000 * ts[0],
        "p90_ms": 1000 * ts[int(0.9 * (len(ts) - 1))],
        "reps": reps,
    }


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
    gflops = 2 * 1024**3 * reps / (time.perf_counter() - start) / 1e9
    counter = FlopCounterMode(display=False)
    with counter:
        policy.predict_action_chunk(obs1, num_steps=10)
    chunk_gflop = counter.get_total_flops() / 1e9
    score_gflop = chunk_gflop * 10 * EPISODE_STEPS
    return {
        "sgemm_1024_gflops_1_thread": gflops,
        "cpu": cpu_model(),
        "chunk_10_ddim_gflop": chunk_gflop,
        "score_8s_episode_gflop": score_gflop,
        "score_8s_episode_s_at_sgemm_rate": score_gflop / gflops,
    }


def speed(
    policy, episode: dict, train_episodes, config: DiffusionConfig, eval_episodes: int, eval_time_limit: float | None
) -> dict:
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
    options = EvaluationOptions("valve", n_episodes=eval_episodes, num_envs=min(256, eval_episodes), nthread=2)
    ev = evaluate(policy, options, time_limit=eval_time_limit)
    r = ev.results["default"]
    out["evaluation"] = {
        "episodes": eval_episodes,
        "wall_s": ev.wall_s,
        "env_steps": r.env_steps,
        "policy_calls": r.policy_calls,
        "success_rate": r.success_rate,
        "time_limit_s": eval_time_limit or 8.0,
        "threads": 2,
    }
    return out


def ood_traces(policy, episodes: list, seed: int, n: int = 20) -> tuple[list, list]:
    """u_t traces on the first n demonstrations' states and on the same states with the valve mount moved beyond the
    training range (+-4 cm in y/z): deterministic per seed."""
    assert policy.shapes.object_dim == 11  # rotation, angle, velocity, goal, mount_pos (3), mount_quat (4)
    scorer = MCDropoutScorer(policy, seed=seed)
    in_traces, out_traces = [], []
    for ep in episodes[:n]:
        in_traces.append(scorer.score_episode(ep))
        obj = ep["object"].copy()
        obj[:, 5] += 0.15  # mount y + 15 cm
        obj[:, 6] += 0.10  # mount z + 10 cm
        out_traces.append(scorer.score_episode({**ep, "object": obj}))
    return in_traces, out_traces


def plot(report: dict, loss: list, in_traces: list, out_traces: list) -> None:
    """docs/benchmarks/policy.png: the training loss, mean u_t per episode on demonstration vs moved-mount states,
    success per difficulty, and the speed lines against their targets."""
    try:
        import matplotlib
    except ImportError:  # the bench extra (make bench) installs it
        print("matplotlib is not installed: no plot", file=sys.stderr)
        return
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    quality, speed = report["quality_state_valve"], report["speed_state_cpu_small"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    ax = axes[0, 0]
    ax.plot(range(1, len(loss) + 1), loss)
    ax.set_yscale("log")
    ax.set_xlabel("epoch")
    ax.set_ylabel("denoising MSE")
    ax.set_title(f"Training, Valve, 50 demos, seed {quality['seed']}")
    ax = axes[0, 1]
    ood = quality["uncertainty_ood"]
    means = [[float(t.mean()) for t in in_traces], [float(t.mean()) for t in out_traces]]
    ax.boxplot(means, showfliers=False)
    for x, values in enumerate(means, start=1):
        ax.scatter(
            np.full(len(values), x) + np.linspace(-0.15, 0.15, len(values)),
            values,
            s=10,
            color=("tab:blue", "tab:red")[x - 1],
            zorder=3,
        )
    ax.set_xticks([1, 2], ["demonstration states", "mount moved 15 / 10 cm"])
    ax.set_yscale("log")
    ax.set_ylabel("mean u_t over an episode")
    ax.set_title(f"MC-dropout u_t (N = 10): {ood['ratio']:.1f}x higher off-distribution")
    ax = axes[1, 0]
    evaluation = quality["evaluation"]
    names = [d for d in ("default", "hard") if d in evaluation]
    rates = [100 * evaluation[d]["success_rate"] for d in names]
    ax.bar(names, rates, color=["tab:green", "tab:olive"][: len(names)])
    ax.axhline(60, color="grey", lw=0.8, ls="--", label="target (Default)")
    for x, r in enumerate(rates):
        ax.text(x + 0.25, r + 1, f"{r:.0f} %", ha="center")
    sweep = report.get("quality_seed_sweep", {}).get("runs", [])
    if sweep:  # every seed of the sweep (seed 0 is the bar)
        for x, key in enumerate(("default_success", "hard_success")):
            ax.scatter(
                [x] * len(sweep),
                [100 * run[key] for run in sweep],
                color="black",
                s=14,
                zorder=3,
                label=f"seeds {', '.join(str(run['seed']) for run in sweep)}" if x == 0 else None,
            )
    ax.set_ylim(0, 105)
    ax.set_ylabel("success over 100 episodes (%)")
    ax.set_title(f"Policy success, state mode, cpu-small (bars: seed {quality['seed']})")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    lines = [
        ("chunk, 10 DDIM\n(ms, <= 30)", speed["chunk_10_ddim_steps"]["median_ms"], 30),
        ("MC N = 10 / single\n(<= 3x)", speed["mc_ratio_batched_vs_single"], 3),
        ("score 8 s episode\n(s, <= 10)", speed["score_8s_episode_s"], 10),
    ]
    ax.bar([n for n, _, _ in lines], [v / t for _, v, t in lines], color="tab:blue")
    for x, (_, v, t) in enumerate(lines):
        ax.text(x, v / t + 0.02, f"{v:.3g}", ha="center")
    ax.axhline(1.0, color="grey", lw=0.8, ls="--")
    ax.set_ylabel("measured / target")
    ax.set_title(f"Speed, one thread, {report['machine']['cpu']}")
    fig.tight_layout()
    fig.savefig(OUT.with_name("policy.png"), dpi=110)
    plt.close(fig)


def quality(args, checkpoint: Path | None) -> tuple[dict, object, list, tuple[list, list]]:
    torch.set_num_threads(2)
    t0 = time.perf_counter()
    demos = collect_expert_demos("valve", 50, seed=args.seed, num_envs=32, nthread=2)
    collect_s = time.perf_counter() - t0
    config = DiffusionConfig.preset("cpu-small", seed=args.seed, **({"epochs": args.epochs} if args.epochs else {}))
    run_dir = ROOT / "var" / "bench" / "policy" / f"state-s{args.seed}"
    if checkpoint is None:
        # a fresh run: the figures are for a whole training, not the continuation of an earlier run's checkpoint
        result = train(
            config, demos.episodes, run_dir, resume=False, progress_bar=True, meta={"task": "valve", "seed": args.seed}
        )
        checkpoint, train_info = (
            result.final_checkpoint,
            {
                "epochs": result.epochs,
                "steps": result.steps,
                "wall_s": result.wall_s,
                "samples_per_s": result.samples_per_s,
                "final_loss": result.loss_history[-1],
                "resumed_from_epoch": result.resumed_from_epoch,
            },
        )
    else:
        train_info = {"checkpoint_reused": str(checkpoint)}
    policy = load_policy(checkpoint)
    ev = evaluate(policy, EvaluationOptions("valve", 100, ("default", "hard"), num_envs=100, nthread=2))
    in_traces, out_traces = ood_traces(policy, demos.episodes, args.seed)
    in_u, out_u = [t.mean() for t in in_traces], [t.mean() for t in out_traces]
    summary = ev.summary()["difficulties"]
    return (
        {
            "task": "valve",
            "obs_mode": "state",
            "preset": "cpu-small",
            "seed": args.seed,
            "demonstrations": {
                "n": len(demos.episodes),
                "seeds": [demos.seeds[0], demos.seeds[-1]],
                "attempts": demos.attempts,
                "steps": int(sum(len(e["action"]) for e in demos.episodes)),
                "collect_s": collect_s,
            },
            "training": train_info,
            "checkpoint": str(checkpoint),
            "evaluation": {"episodes_per_difficulty": 100, "seeds": "1000000 + i", **summary},
            "default_success_rate": summary["default"]["success_rate"],
            "acceptance_default_success_ge_0_6": summary["default"]["success_rate"] >= 0.6,
            "uncertainty_ood": {
                "mean_u_demo_states": float(np.mean(in_u)),
                "mean_u_mount_moved_15cm_y_10cm_z": float(np.mean(out_u)),
                "ratio": float(np.mean(out_u) / np.mean(in_u)),
                "episodes": len(in_u),
            },
        },
        policy,
        demos.episodes,
        (in_traces, out_traces),
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--epochs", type=int, default=None)
    parser.add_argument("--skip-quality", action="store_true")
    parser.add_argument("--skip-rgb", action="store_true")
    parser.add_argument("--checkpoint", type=Path, default=None)
    parser.add_argument("--rgb-eval-episodes", type=int, default=16)
    parser.add_argument("--plot-only", action="store_true", help="redraw policy.png from policy.json")
    parser.add_argument(
        "--seed-sweep",
        default=None,
        metavar="1,2",
        help="only the quality run (demos, training, evaluation) for more seeds, added to policy.json",
    )
    args = parser.parse_args()
    if args.plot_only:
        replot()
        return
    if args.seed_sweep:
        seed_sweep(args, [int(seed) for seed in args.seed_sweep.split(",")])
        return
    report: dict = {
        "machine": {
            "cpus": os.cpu_count(),
            "cpu": cpu_model(),
            "platform": platform.platform(),
            "torch": torch.__version__,
            "load_average_at_start": os.getloadavg(),
        },
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    previous = json.loads(OUT.read_text()) if OUT.exists() else {}
    if args.skip_quality:
        report["quality_state_valve"] = previous.get("quality_state_valve")
        demos = collect_expert_demos("valve", 50, seed=args.seed, num_envs=32, nthread=2).episodes
        ckpt = args.checkpoint or (
            Path(report["quality_state_valve"]["checkpoint"]) if report["quality_state_valve"] else None
        )
        policy = load_policy(ckpt) if ckpt and Path(ckpt).exists() else None
        if policy is None:
            ds = EpisodeDataset(demos, DiffusionConfig.preset("cpu-small"))
            policy = build_policy(DiffusionConfig.preset("cpu-small"), ds)
    else:
        report["quality_state_valve"], policy, demos, traces = quality(args, args.checkpoint)
        print(json.dumps(report["quality_state_valve"], indent=1))
    if previous.get("speed_state_cpu_small"):  # kept for comparison: machines (and code) differ between runs
        report["speed_state_cpu_small_previous_run"] = {
            "date": previous.get("date"),
            "machine": previous.get("machine"),
            **previous["speed_state_cpu_small"],
        }
    state_cfg = DiffusionConfig.preset("cpu-small")
    report["speed_state_cpu_small"] = speed(policy, demos[0], demos, state_cfg, 256, None)
    print(json.dumps(report["speed_state_cpu_small"], indent=1))
    if args.skip_rgb:
        report["speed_rgb96_cpu_small"] = previous.get("speed_rgb96_cpu_small")
    else:
        rgb_cfg = DiffusionConfig.preset("cpu-small-rgb")
        rgb_demos = collect_expert_demos(
            "valve", 4, seed=args.seed, cameras=("wrist", "external"), image_size=(96, 96)
        ).episodes
        ds = EpisodeDataset(rgb_demos, rgb_cfg)
        rgb_policy = build_policy(rgb_cfg, ds)
        rgb = speed(rgb_policy, rgb_demos[0], rgb_demos, rgb_cfg, args.rgb_eval_episodes, None)
        per_episode = rgb["evaluation"]["wall_s"] / args.rgb_eval_episodes
        rgb["evaluation"]["note"] = (
            f"untrained policy (runs every episode to the 8 s limit); measured on "
            f"{args.rgb_eval_episodes} episodes, 256 extrapolated linearly"
        )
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
    report["runs"] = {
        "quality": "this run" if not args.skip_quality else "previous run (kept)",
        "rgb": "this run" if not args.skip_rgb else "previous run (kept)",
    }
    report["gpu_paper_preset_train_step"] = "not measured: no GPU machine was lent to this task"
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {OUT}")
    if not args.skip_quality:
        plot(report, load_checkpoint(report["quality_state_valve"]["checkpoint"])["history"]["loss"], *traces)


def seed_sweep(args, seeds: list[int]) -> None:
    """The quality figures for other seeds (demonstrations and training both follow the seed), beside seed 0's."""

    def summary(result: dict) -> dict:
        return {
            "seed": result["seed"],
            "default_success": result["evaluation"]["default"]["success_rate"],
            "hard_success": result["evaluation"]["hard"]["success_rate"],
            "final_loss": result["training"]["final_loss"],
            "train_wall_s": result["training"]["wall_s"],
            "ood_ratio": result["uncertainty_ood"]["ratio"],
        }

    report = json.loads(OUT.read_text())
    runs = [summary(report["quality_state_valve"])]
    for seed in seeds:
        result, *_ = quality(argparse.Namespace(**{**vars(args), "seed": seed}), None)
        runs.append(summary(result))
        print(json.dumps(runs[-1]))
    default = [run["default_success"] for run in runs]
    report["quality_seed_sweep"] = {
        "preset": "cpu-small",
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "runs": runs,
        "default_success_mean": float(np.mean(default)),
        "default_success_min": float(np.min(default)),
        "all_default_ge_0_6": all(d >= 0.6 for d in default),
    }
    OUT.write_text(json.dumps(report, indent=1) + "\n")
    print(f"wrote {OUT}")


def replot() -> None:
    """Redraw policy.png from policy.json and its checkpoint; the u_t traces are recomputed (deterministic per
    seed) and must reproduce the recorded means."""
    report = json.loads(OUT.read_text())
    quality = report["quality_state_valve"]
    checkpoint = load_checkpoint(quality["checkpoint"])
    policy = load_policy(quality["checkpoint"])
    torch.set_num_threads(2)
    demos = collect_expert_demos("valve", 50, seed=quality["seed"], num_envs=32, nthread=2).episodes
    in_traces, out_traces = ood_traces(policy, demos, quality["seed"])
    recorded = quality["uncertainty_ood"]["mean_u_demo_states"]
    if not np.isclose(np.mean([t.mean() for t in in_traces]), recorded, rtol=1e-6):
        sys.exit(f"the checkpoint's u_t no longer reproduces policy.json's ({recorded}): rerun the benchmark")
    plot(report, checkpoint["history"]["loss"], in_traces, out_traces)
    print(f"wrote {OUT.with_name('policy.png')}")


if __name__ == "__main__":
    main()
