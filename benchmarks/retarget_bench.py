"""Retargeting benchmark: our joint wrist + finger solver (Eq. 1) against dex-retargeting's vector optimiser.

Same hand (our xhand_right MJCF exported to URDF for dex-retargeting), same human keypoint streams, same
information for both:

* streams: the scripted experts (`vrdagger.operators.experts`) solving valve, drawer and pan, streamed as the 25
  WebXR joints of the parametric human hand (`vrdagger.operators.human_hand`, human proportions, scaled by
  `--hand-scale`) - the keypoints a live session received while the expert succeeded through it
  (`vrdagger.live.keypoint_driver`) -; and `recorded_style`, the same streams as a headset delivers them
  (`vrdagger.retarget.synthetic_hand.corrupt`: position and orientation jitter, bursts of lost tracking, rare wild
  joints). Nothing is generated from the robot hand's own kinematics.
* calibration: one hand-size scale from an open hand (`vrdagger.retarget.calibration`), applied for both.
* tracking losses (flag clear, or joints that are not a plausible hand): both hold their last pose.
* wrist: ours solves it jointly from keypoint positions; dex-retargeting solves the fingers in the wrist frame
  that the tracker's wrist joint gives (its pose, held while lost), the robot's wrist site on the human wrist.
* error: per frame, mean distance between the robot's fingertips (world) and the operator's calibrated,
  noise-free fingertips (world), lost frames included.

Reports per-frame solve time (one core; wall and thread CPU time) p50 / p99 and fingertip error. Writes
docs/benchmarks/retarget.json and docs/benchmarks/retarget_error.png (error over time, both solvers).

    .venv/bin/python benchmarks/retarget_bench.py [--seeds 3] [--skip-dex]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np
from machine import cpu_model

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "benchmarks" / "retarget.json"
PLOT = ROOT / "docs" / "benchmarks" / "retarget_error.png"
EMBODIMENT = "xhand_right"
TARGETS = {"time_ms_p50": 0.3, "time_ms_p99": 1.0}
FINGERTIPS = ("thumb-tip", "index-finger-tip", "middle-finger-tip", "ring-finger-tip", "pinky-finger-tip")


def core_speed() -> dict:
    """What one core of this machine does with small Python and numpy work (the solver's kind of work)."""
    import timeit

    a = np.random.default_rng(0).random((64, 64))
    loop = min(timeit.repeat("sum(range(1000))", number=2000, repeat=5)) / 2000
    matmul = min(timeit.repeat(lambda: a @ a, number=2000, repeat=5)) / 2000
    small = min(timeit.repeat(lambda: np.add(a[0], a[1]), number=20000, repeat=5)) / 20000
    return {
        "cpu": cpu_model(),
        "python_sum_range_1000_us": loop * 1e6,
        "numpy_matmul_64_us": matmul * 1e6,
        "numpy_small_ufunc_us": small * 1e6,
    }


def expert_streams(tasks: list[str], seeds: int, control_hz: float, hand_scale: float) -> dict[str, list[dict]]:
    """Per task, the keypoint streams the expert's episodes sent (segments, one per seed)."""
    from vrdagger.live.config import LiveConfig
    from vrdagger.live.keypoint_driver import KeypointDriver
    from vrdagger.operators.experts import make_expert
    from vrdagger.operators.experts.postures import posture
    from vrdagger.operators.human_hand import HumanHandModel, keypoints_for_command

    hand = HumanHandModel(scale=hand_scale)
    out = {}
    for task in tasks:
        driver = KeypointDriver(
            LiveConfig(task=task, embodiment=EMBODIMENT, seed=0, control_hz=control_hz, time_limit=8.0, record=False),
            controller_factory=lambda env, seed: make_expert(env, seed=seed),
            keypoints=lambda q, p, rot: keypoints_for_command(EMBODIMENT, q, p, rot, hand),
            open_hand_q=posture(EMBODIMENT, "open"),
        )
        segments = []
        for seed in range(seeds):
            outcome = driver.run_episode(seed, keep_keypoints=True)
            joints = np.stack(driver.keypoints_sent).astype(np.float64)
            segments.append(
                {
                    "seed": seed,
                    "success": outcome.success,
                    "clean": joints,
                    "joints": joints,
                    "tracked": np.ones(len(joints), bool),
                }
            )
        driver.close()
        out[f"expert_{task}"] = segments
    return out


def open_hand(hand_scale: float) -> np.ndarray:
    from vrdagger.operators.experts.postures import posture
    from vrdagger.operators.human_hand import HumanHandModel, keypoints_for_command

    return keypoints_for_command(
        EMBODIMENT, posture(EMBODIMENT, "open"), np.zeros(3), np.eye(3), HumanHandModel(scale=hand_scale)
    )[:, :3]


def usable(joints: np.ndarray, tracked: bool) -> bool:
    from vrdagger.retarget.hand_input import plausibility

    return bool(tracked) and not plausibility(joints[:, :3], None, 0.35, 3.0)


def run_ours(rt, segments: list[dict], cal, dt: float) -> dict:
    times, cpu, errors = [], [], []
    tips = rt.fingertip_sites
    truth_index = rt.fingertip_joints
    t = 0.0
    for seg in segments:
        rt.reset()
        for joints, clean, tracked in zip(seg["joints"], seg["clean"], seg["tracked"], strict=True):
            ok = usable(joints, tracked)
            human = cal.apply(joints[:, :3]) if ok else np.zeros((25, 3))
            w0, c0 = time.perf_counter(), time.thread_time()
            r = rt.solve(human, t, ok)
            w1, c1 = time.perf_counter(), time.thread_time()
            if ok:
                times.append(w1 - w0)
                cpu.append(c1 - c0)
            truth = cal.apply(clean[:, :3])[truth_index]
            got = rt.robot_keypoints_world(r.q, r.rot, r.trans)[tips]
            errors.append(float(np.linalg.norm(got - truth, axis=1).mean()))
            t += dt
        t += 10.0  # a new episode: as after a long loss
    return {"times": times, "cpu": cpu, "errors": errors}


def run_dex(rt, segments: list[dict], cal, urdf: Path) -> dict:
    from dex_retargeting.retargeting_config import RetargetingConfig
    from vrdagger.geometry.rotations import quat_to_mat
    from vrdagger.retarget.synthetic_hand import WEBXR_FROM_HAND

    site = {k: rt.spec.keypoints[k] for k in rt.keypoint_names}
    names = rt.keypoint_names
    vec = rt.vectors  # the same vector pairs as ours (wrist -> keypoints, thumb tip -> fingertips)
    cfg = RetargetingConfig.from_dict(
        {
            "type": "vector",
            "urdf_path": str(urdf),
            "wrist_link_name": rt.spec.root_body,
            "target_joint_names": list(rt.spec.joint_names),
            "target_origin_link_names": [site[names[i]] for i in vec.ro],
            "target_task_link_names": [site[names[i]] for i in vec.rt],
            "target_link_human_indices": [list(map(int, vec.ho)), list(map(int, vec.ht))],
            "scaling_factor": 1.0,
            "low_pass_alpha": 1.0,
        }
    )
    retargeting = cfg.build()
    robot = retargeting.optimizer.robot
    tip_links = [robot.get_link_index(site[k]) for k in FINGERTIPS]
    wrist_offset = rt.kin.evaluate(rt.default_q, jacobian=False).sites[names.index("wrist")]  # root frame
    truth_index = rt.fingertip_joints
    times, cpu, errors = [], [], []
    for seg in segments:
        retargeting.reset()
        qpos = retargeting.get_qpos()
        rot_root, p_root = np.eye(3), np.zeros(3)
        seen = False
        for joints, clean, tracked in zip(seg["joints"], seg["clean"], seg["tracked"], strict=True):
            if usable(joints, tracked):
                human = cal.apply(joints[:, :3])
                # the tracker's wrist pose -> the robot root (robot wrist site on the human wrist joint)
                rot_root = quat_to_mat(joints[0, 3:7]) @ WEBXR_FROM_HAND.T
                p_root = human[0] - rot_root @ wrist_offset
                local = (human - p_root) @ rot_root
                ref = local[vec.ht] - local[vec.ho]
                w0, c0 = time.perf_counter(), time.thread_time()
                qpos = retargeting.retarget(ref)
                w1, c1 = time.perf_counter(), time.thread_time()
                times.append(w1 - w0)
                cpu.append(c1 - c0)
                seen = True
            # lost: hold the last solution and the last wrist pose (as ours does)
            robot.compute_forward_kinematics(qpos)
            tips_local = np.array([robot.get_link_pose(i)[:3, 3] for i in tip_links])
            got = tips_local @ rot_root.T + p_root if seen else np.full((len(tip_links), 3), np.nan)
            truth = cal.apply(clean[:, :3])[truth_index]
            errors.append(float(np.linalg.norm(got - truth, axis=1).mean()) if seen else float("nan"))
    return {"times": times, "cpu": cpu, "errors": errors}


def describe(run: dict) -> dict:
    t, c = np.asarray(run["times"]) * 1e3, np.asarray(run["cpu"]) * 1e3
    e = np.asarray(run["errors"], float)
    e = e[np.isfinite(e)]
    return {
        "time_ms_p50": float(np.percentile(t, 50)),
        "time_ms_p99": float(np.percentile(t, 99)),
        "time_ms_mean": float(t.mean()),
        "cpu_ms_p50": float(np.percentile(c, 50)),
        "cpu_ms_p99": float(np.percentile(c, 99)),
        "solved_frames": len(t),
        "fingertip_error_m_mean": float(e.mean()),
        "fingertip_error_m_p95": float(np.percentile(e, 95)),
    }


def plot(curves: dict[str, dict[str, list[float]]], dt: float) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing (pip install -e 'backend[bench]'): no plot", file=sys.stderr)
        return
    fig, axes = plt.subplots(len(curves), 1, figsize=(10, 2.2 * len(curves)), sharex=False, squeeze=False)
    for ax, (name, c) in zip(axes[:, 0], curves.items(), strict=True):
        tt = np.arange(len(c["ours"])) * dt
        ax.plot(tt, np.array(c["ours"]) * 1e3, label="ours (wrist + fingers, Eq. 1)", lw=0.8)
        if "dex" in c:
            ax.plot(tt, np.array(c["dex"]) * 1e3, label="dex-retargeting vector (fingers, tracker wrist)", lw=0.8)
        ax.set_ylabel("fingertip err (mm)")
        ax.set_title(name, fontsize=9)
        ax.legend(loc="upper right", fontsize=7)
    axes[-1, 0].set_xlabel("stream time (s), episodes back to back")
    fig.tight_layout()
    fig.savefig(PLOT, dpi=100)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=3, help="expert episodes per task")
    parser.add_argument("--tasks", default="valve,drawer,pan")
    parser.add_argument("--control-hz", type=float, default=50.0, help="stream rate (the live control rate)")
    parser.add_argument("--hand-scale", type=float, default=1.1, help="operator hand vs the model's adult hand")
    parser.add_argument("--skip-dex", action="store_true")
    args = parser.parse_args()
    cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    if cpus:
        os.sched_setaffinity(0, {cpus[-1]})  # one core
    from vrdagger.retarget.calibration import calibrate
    from vrdagger.retarget.retargeter import Retargeter
    from vrdagger.retarget.synthetic_hand import corrupt

    load_start = os.getloadavg()
    started = time.perf_counter()
    rt = Retargeter(EMBODIMENT)
    cal = calibrate([open_hand(args.hand_scale)], rt)
    streams = expert_streams(args.tasks.split(","), args.seeds, args.control_hz, args.hand_scale)
    noisy = []
    for k, seg in enumerate(s for segs in streams.values() for s in segs):
        joints, tracked = corrupt(seg["clean"], seed=100 + k)
        noisy.append({**seg, "joints": joints, "tracked": tracked})
    streams["recorded_style"] = noisy
    urdf = None
    if not args.skip_dex:
        from vrdagger.sim.urdf_export import export_urdf

        urdf = Path(tempfile.mkdtemp()) / f"{EMBODIMENT}.urdf"
        export_urdf(rt.spec, urdf)
    dt = 1.0 / args.control_hz
    result = {
        "benchmark": "retarget",
        "hand": EMBODIMENT,
        "stream_hz": args.control_hz,
        "operator_hand_scale": args.hand_scale,
        "calibrated_scale": cal.scale,
        "machine": {
            "cpus": os.cpu_count(),
            "pinned_to_cpu": cpus[-1] if cpus else None,
            "loadavg_at_start": load_start,
        },
        "ours": {"iterations": rt.config.iterations, "wrist": "solved jointly from keypoint positions"},
        "dex_retargeting": {
            "optimizer": "vector (nlopt SLSQP)",
            "vectors": "the same pairs as ours",
            "wrist": "the tracked wrist joint's pose, held while lost",
        },
        "targets": TARGETS,
        "streams": {},
    }
    curves: dict[str, dict[str, list[float]]] = {}
    pooled: dict[str, dict[str, list]] = {
        "ours": {"times": [], "cpu": [], "errors": []},
        "dex": {"times": [], "cpu": [], "errors": []},
    }
    for name, segments in streams.items():
        frames = int(sum(len(s["joints"]) for s in segments))
        entry = {
            "frames": frames,
            "episodes": len(segments),
            "expert_success": [bool(s["success"]) for s in segments],
            "lost_frames": int(sum((~s["tracked"]).sum() for s in segments)),
        }
        ours = run_ours(rt, segments, cal, dt)
        entry["ours"] = describe(ours)
        curves[name] = {"ours": ours["errors"]}
        for k in pooled["ours"]:
            pooled["ours"][k] += ours[k]
        if urdf is not None:
            try:
                dex = run_dex(rt, segments, cal, urdf)
                entry["dex_retargeting_vector"] = describe(dex)
                curves[name]["dex"] = dex["errors"]
                for k in pooled["dex"]:
                    pooled["dex"][k] += dex[k]
            except Exception as exc:  # noqa: BLE001 - report, keep our numbers
                entry["dex_retargeting_vector"] = {"error": f"{type(exc).__name__}: {exc}"}
        result["streams"][name] = entry
        print(name, json.dumps(entry), file=sys.stderr)
    result["all_streams"] = {"ours": describe(pooled["ours"])}
    met = {
        "p50<=0.3ms": result["all_streams"]["ours"]["time_ms_p50"] <= TARGETS["time_ms_p50"],
        "p99<=1ms": result["all_streams"]["ours"]["time_ms_p99"] <= TARGETS["time_ms_p99"],
    }
    if pooled["dex"]["times"]:
        result["all_streams"]["dex_retargeting_vector"] = describe(pooled["dex"])
        met["error_mean<=dex"] = all(
            e["ours"]["fingertip_error_m_mean"] <= e["dex_retargeting_vector"]["fingertip_error_m_mean"]
            for e in result["streams"].values()
            if "fingertip_error_m_mean" in e.get("dex_retargeting_vector", {})
        )
    result["targets_met"] = met
    result["machine"]["loadavg_at_end"] = os.getloadavg()
    result["machine"].update(core_speed())
    if OUT.exists():  # kept for comparison: the same code runs at very different speeds on different 2-core hosts
        previous = json.loads(OUT.read_text())
        result["previous_run"] = {
            "machine": previous.get("machine"),
            "all_streams": previous.get("all_streams"),
            "targets_met": previous.get("targets_met"),
        }
        before = (previous.get("all_streams") or {}).get("ours", {}).get("time_ms_p50")
        if before:  # a change is a regression only beyond noise: p50 within 10 % of the previous run
            ratio = result["all_streams"]["ours"]["time_ms_p50"] / before
            result["p50_vs_previous"] = {"ratio": ratio, "within_10_percent": ratio <= 1.10}
    result["wall_s"] = time.perf_counter() - started
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    plot(curves, dt)
    print(json.dumps({"all_streams": result["all_streams"], "targets_met": met}, indent=1))


if __name__ == "__main__":
    main()
