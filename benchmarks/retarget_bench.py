"""Retargeting benchmark: our joint wrist + finger solver (Eq. 1) against dex-retargeting's vector optimiser.

Same hand (our xhand_right MJCF exported to URDF for dex-retargeting), same human keypoint streams: a scripted
expert-style stream and a recorded-style one (jitter, tracking losses, glitches). Ours solves the wrist jointly
from world-frame keypoints; dex-retargeting gets the wrist frame from the stream's ground truth (as a tracker's
wrist pose) and solves the fingers only. Reports per-frame time p50 / p99 (one core) and fingertip error
(world frame, against the ground-truth robot fingertips). Writes docs/benchmarks/retarget.json and a plot.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/retarget_bench.py [--frames 2700]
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

import numpy as np
from vrdagger.teleop.calibration import calibrate
from vrdagger.teleop.hand_input import plausibility
from vrdagger.teleop.retargeter import Retargeter
from vrdagger.teleop.synthetic_hand import recorded_style, scripted_motion

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "benchmarks" / "retarget.json"
PLOT = ROOT / "docs" / "benchmarks" / "retarget_error.png"


def pct(a, q):
    return float(np.percentile(np.asarray(a) * 1e3, q))


def run_ours(rt: Retargeter, stream, scale: float):
    rt.reset()
    cal = calibrate([stream[0].joints[:, :3]], rt) if stream[0].tracked else None
    times, errors = [], []
    for s in stream:
        pos = s.joints[:, :3].astype(float)
        ok = s.tracked and not plausibility(pos, None, 0.35, 3.0)
        human = cal.apply(pos) if cal else pos
        t0 = time.perf_counter()
        r = rt.solve(human, s.time, ok)
        times.append(time.perf_counter() - t0)
        truth = rt.robot_keypoints_world(s.q, s.rot, s.trans)[rt.fingertip_sites]
        got = rt.robot_keypoints_world(r.q, r.rot, r.trans)[rt.fingertip_sites]
        errors.append(float(np.linalg.norm(got - truth, axis=1).mean()))
    return times, errors


def run_dex(rt: Retargeter, stream, urdf: Path, scale: float):
    from dex_retargeting.retargeting_config import RetargetingConfig

    names = rt.keypoint_names
    origin = [n for n in names if n != "wrist"]
    tips = ["thumb-tip", "index-finger-tip", "middle-finger-tip", "ring-finger-tip", "pinky-finger-tip"]
    links = {n: rt.spec.keypoints[n] for n in names}
    cfg = RetargetingConfig.from_dict({
        "type": "vector", "urdf_path": str(urdf), "wrist_link_name": rt.spec.root_body,
        "target_joint_names": list(rt.spec.joint_names),
        "target_origin_link_names": [links["wrist"]] * len(origin),
        "target_task_link_names": [links[n] for n in origin],
        "target_link_human_indices": [[0] * len(origin),
                                      [__import__("vrdagger.protocol.frames", fromlist=["x"]).HAND_JOINTS.index(n)
                                       for n in origin]],
        "scaling_factor": 1.0, "low_pass_alpha": 1.0})
    retargeting = cfg.build()
    opt = retargeting.optimizer
    robot = opt.robot
    tip_links = [robot.get_link_index(links[n]) for n in tips]
    times, errors = [], []
    last = None
    for s in stream:
        pos = s.joints[:, :3].astype(float)
        ok = s.tracked and not plausibility(pos, None, 0.35, 3.0)
        if ok:
            local = (pos - s.trans) @ s.rot  # tracker's wrist frame (ground truth wrist pose)
            ref = local[opt.target_link_human_indices[1]] - local[opt.target_link_human_indices[0]]
            t0 = time.perf_counter()
            qpos = retargeting.retarget(ref)
            times.append(time.perf_counter() - t0)
            last = qpos
        qpos = last if last is not None else np.zeros(len(rt.spec.joint_names))
        robot.compute_forward_kinematics(qpos)
        got_local = np.array([robot.get_link_pose(i)[:3, 3] for i in tip_links])
        got = got_local @ s.rot.T + s.trans
        truth = rt.robot_keypoints_world(s.q, s.rot, s.trans)[rt.fingertip_sites]
        errors.append(float(np.linalg.norm(got - truth, axis=1).mean()))
    return times, errors


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=2700)
    parser.add_argument("--skip-dex", action="store_true")
    args = parser.parse_args()
    try:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    except (AttributeError, OSError):
        pass
    rt = Retargeter("xhand_right")
    scale = 1.0
    clean = scripted_motion(rt, args.frames, seed=0, hand_scale=scale)
    streams = {"scripted": clean, "recorded_style": recorded_style(clean, seed=1)}
    result = {"benchmark": "retarget", "hand": "xhand_right", "frames_per_stream": args.frames, "rate_hz": 90,
              "machine": {"cpus": os.cpu_count(), "loadavg_at_start": os.getloadavg()},
              "ours": {"iterations": rt.config.iterations, "wrist": "solved jointly"}, "streams": {}}
    curves = {}
    urdf = None
    if not args.skip_dex:
        from vrdagger.teleop.urdf_export import export_urdf

        urdf = Path(tempfile.mkdtemp()) / "xhand_right.urdf"
        export_urdf(rt.spec, urdf)
    for name, stream in streams.items():
        t, e = run_ours(rt, stream, scale)
        entry = {"ours": {"time_ms_p50": pct(t, 50), "time_ms_p99": pct(t, 99), "time_ms_mean": float(np.mean(t) * 1e3),
                          "fingertip_error_m_mean": float(np.mean(e)), "fingertip_error_m_p95": float(np.percentile(e, 95))}}
        curves[name] = {"ours": e}
        if urdf is not None:
            try:
                td, ed = run_dex(rt, stream, urdf, scale)
                entry["dex_retargeting_vector"] = {
                    "time_ms_p50": pct(td, 50), "time_ms_p99": pct(td, 99), "time_ms_mean": float(np.mean(td) * 1e3),
                    "fingertip_error_m_mean": float(np.mean(ed)), "fingertip_error_m_p95": float(np.percentile(ed, 95)),
                    "wrist": "ground-truth wrist pose given (fingers only)"}
                curves[name]["dex"] = ed
            except Exception as exc:  # noqa: BLE001 - report, keep our numbers
                entry["dex_retargeting_vector"] = {"error": f"{type(exc).__name__}: {exc}"}
        result["streams"][name] = entry
        print(name, json.dumps(entry), file=sys.stderr)
    s = result["streams"]["scripted"]["ours"]
    result["targets_met"] = {"p50<=0.3ms": s["time_ms_p50"] <= 0.3, "p99<=1ms": s["time_ms_p99"] <= 1.0}
    result["machine"]["loadavg_at_end"] = os.getloadavg()
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(len(curves), 1, figsize=(9, 5), sharex=True)
        for ax, (name, c) in zip(np.atleast_1d(axes), curves.items(), strict=True):
            tt = np.arange(len(c["ours"])) / 90
            ax.plot(tt, np.array(c["ours"]) * 1e3, label="ours (wrist + fingers, Eq. 1)", lw=0.8)
            if "dex" in c:
                ax.plot(tt, np.array(c["dex"]) * 1e3, label="dex-retargeting vector (fingers)", lw=0.8)
            ax.set_ylabel("fingertip error (mm)")
            ax.set_title(name)
            ax.legend(loc="upper right")
        axes[-1].set_xlabel("time (s)")
        fig.tight_layout()
        fig.savefig(PLOT, dpi=110)
    except ImportError:
        print("matplotlib missing: no plot", file=sys.stderr)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
