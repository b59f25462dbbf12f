"""Synthetic human hand streams in the WebXR layout, with ground truth, for tests, the client and benchmarks.

`human_keypoints(retargeter, q, rot, trans)` places the 25 WebXR joints of a human hand that *is* the robot hand
in pose (q, T), scaled about the wrist by `hand_scale` (an operator's hand is larger or smaller than the robot's):
joints with a robot counterpart sit on it, the others (metacarpal bases, distal phalanges; for a gripper the
unused fingers) are interpolated or taken from a template of an open hand. Orientations follow the WebXR joint
convention (-Z along the bone towards the tip, +Y dorsal) from the wrist rotation.

`scripted_motion` drives (q, T) through reach / grasp / rotate cycles, `corrupt` / `recorded_style` add what real
tracking does: Gaussian jitter, brief tracking losses, and rare glitches (a joint thrown metres away).

These streams are generated from the robot hand's own kinematics (a human hand that *is* the robot hand), which
makes them ground truth for testing the solver; they are not a fair benchmark input. The retargeting benchmark
uses the parametric human hand of `vrdagger.operators.human_hand` driven by the scripted experts instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vrdagger.geometry import lie
from vrdagger.geometry.rotations import mat_to_quat, quat_mul
from vrdagger.protocol.frames import HAND_JOINTS, HandFrame

J = {name: i for i, name in enumerate(HAND_JOINTS)}
# open right hand in the hand frame (+x distal, +y radial/thumb side, +z dorsal), metres
_TEMPLATE = {
    "wrist": (0.0, 0.0, 0.0),
    "thumb-metacarpal": (0.022, 0.030, -0.006),
    "thumb-phalanx-proximal": (0.046, 0.062, -0.006),
    "thumb-phalanx-distal": (0.066, 0.089, -0.006),
    "thumb-tip": (0.086, 0.116, -0.006),
}
_FINGERS = (
    ("index", 0.027, 0.096, (0.045, 0.025, 0.020)),
    ("middle", 0.005, 0.099, (0.048, 0.028, 0.020)),
    ("ring", -0.017, 0.095, (0.045, 0.025, 0.019)),
    ("pinky", -0.037, 0.087, (0.036, 0.020, 0.017)),
)
for _f, _y, _x0, _lens in _FINGERS:
    _TEMPLATE[f"{_f}-finger-metacarpal"] = (0.02, 0.4 * _y, 0.0)
    _x = _x0
    _TEMPLATE[f"{_f}-finger-phalanx-proximal"] = (_x, _y, 0.0)
    for _name, _len in zip(("intermediate", "distal"), _lens[:2], strict=True):
        _x += _len
        _TEMPLATE[f"{_f}-finger-phalanx-{_name}"] = (_x, _y, 0.0)
    _TEMPLATE[f"{_f}-finger-tip"] = (_x + _lens[2], _y, 0.0)
TEMPLATE = np.array([_TEMPLATE[name] for name in HAND_JOINTS])
WEBXR_FROM_HAND = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # columns: X=-y, Y=z, Z=-x


def human_keypoints(
    retargeter, q: np.ndarray, rot: np.ndarray, trans: np.ndarray, hand_scale: float = 1.0
) -> np.ndarray:
    """(25, 7) WebXR joints (px, py, pz, qw, qx, qy, qz), world frame, of a human hand matching the robot pose."""
    local = TEMPLATE.copy()
    robot = retargeter.kin.evaluate(np.asarray(q, float), jacobian=False).sites
    for k, name in enumerate(retargeter.keypoint_names):
        local[J[name]] = robot[k]
    for f in ("index", "middle", "ring", "pinky"):
        p, i, d, t = (
            J[f"{f}-finger-phalanx-proximal"],
            J[f"{f}-finger-phalanx-intermediate"],
            J[f"{f}-finger-phalanx-distal"],
            J[f"{f}-finger-tip"],
        )
        if (
            f"{f}-finger-phalanx-distal" not in retargeter.keypoint_names
            and f"{f}-finger-tip" in retargeter.keypoint_names
        ):
            local[d] = local[i] + 0.55 * (local[t] - local[i])
        m = J[f"{f}-finger-metacarpal"]
        if f"{f}-finger-metacarpal" not in retargeter.keypoint_names:
            local[m] = 0.25 * local[p]
    world = (hand_scale * local) @ rot.T + trans
    quat = mat_to_quat(rot @ WEBXR_FROM_HAND)
    return np.concatenate([world, np.broadcast_to(quat, (25, 4))], axis=1)


@dataclass
class StreamSample:
    time: float
    joints: np.ndarray  # (25, 7)
    tracked: bool
    q: np.ndarray  # ground-truth robot pose that generated it
    rot: np.ndarray
    trans: np.ndarray


def scripted_motion(
    retargeter,
    n_frames: int,
    rate_hz: float = 90.0,
    seed: int = 0,
    start: np.ndarray | None = None,
    hand_scale: float = 1.0,
) -> list[StreamSample]:
    """Reach, close the hand, rotate the wrist, open, move on: smooth like an operator's hand."""
    rng = np.random.default_rng(seed)
    lo, hi = retargeter.lower, retargeter.upper
    open_q = np.clip(np.zeros(retargeter.n), lo, hi)
    closed_q = lo + (0.35 + 0.5 * rng.random(retargeter.n)) * (hi - lo)
    base = np.array([0.25, 0.0, 1.0]) if start is None else np.asarray(start, float)
    phase = rng.uniform(0, 2 * np.pi, 3)
    out = []
    for k in range(n_frames):
        t = k / rate_hz
        close = 0.5 - 0.5 * np.cos(2 * np.pi * t / 2.4)
        q = open_q + close * (closed_q - open_q)
        trans = base + 0.08 * np.sin(2 * np.pi * t / np.array([3.1, 4.3, 5.7]) + phase)
        rot = lie.so3_exp(
            np.array(
                [
                    0.6 * np.sin(2 * np.pi * t / 3.7),
                    0.3 * np.sin(2 * np.pi * t / 5.3),
                    0.4 * np.sin(2 * np.pi * t / 4.1),
                ]
            )
        )
        out.append(StreamSample(t, human_keypoints(retargeter, q, rot, trans, hand_scale), True, q, rot, trans))
    return out


def corrupt(
    joints: np.ndarray,
    seed: int = 0,
    noise_m: float = 0.003,
    loss_rate: float = 0.004,
    loss_frames: tuple[int, int] = (5, 40),
    glitch_rate: float = 0.002,
    noise_rad: float = 0.02,
) -> tuple[np.ndarray, np.ndarray]:
    """Tracking as a headset delivers it, for a clean stream (N, 25, 7): Gaussian jitter on the positions (std
    `noise_m`) and orientations (a rotation of std `noise_rad` per axis, applied in the joint frame), bursts of lost
    tracking (joints zero, flag clear), and rare wild joints (a joint thrown metres away, flag still set).
    Returns (joints, tracked)."""
    rng = np.random.default_rng(seed)
    out = np.array(joints, dtype=float, copy=True)
    tracked = np.ones(len(out), bool)
    lost = 0
    for k in range(len(out)):
        out[k, :, :3] += rng.normal(0.0, noise_m, (25, 3))
        if noise_rad > 0:
            half = 0.5 * rng.normal(0.0, noise_rad, (25, 3))
            dq = np.concatenate([np.ones((25, 1)), half], axis=1)
            q = quat_mul(out[k, :, 3:7], dq)
            out[k, :, 3:7] = q / np.linalg.norm(q, axis=1, keepdims=True)
        if lost == 0 and rng.random() < loss_rate:
            lost = int(rng.integers(*loss_frames))
        if lost:
            lost -= 1
            out[k] = 0.0
            tracked[k] = False
        elif rng.random() < glitch_rate:
            out[k, int(rng.integers(25)), :3] += rng.normal(0, 50.0, 3)
    return out, tracked


def recorded_style(
    samples: list[StreamSample],
    seed: int = 0,
    noise_m: float = 0.003,
    loss_rate: float = 0.004,
    loss_frames: tuple[int, int] = (5, 40),
    glitch_rate: float = 0.002,
) -> list[StreamSample]:
    """`corrupt` applied to a stream of samples (ground truth kept)."""
    joints, tracked = corrupt(np.stack([s.joints for s in samples]), seed, noise_m, loss_rate, loss_frames, glitch_rate)
    return [
        StreamSample(s.time, j, bool(t), s.q, s.rot, s.trans) for s, j, t in zip(samples, joints, tracked, strict=True)
    ]


def hand_frame(sample: StreamSample, seq: int, client_time: float, buttons: int = 0, side: str = "right") -> HandFrame:
    empty = np.zeros((25, 7), np.float32)
    joints = sample.joints.astype(np.float32)
    head = np.array([0.0, 0.0, 1.5, 1.0, 0.0, 0.0, 0.0], np.float32)
    return HandFrame(
        seq=seq,
        time=client_time,
        left_tracked=sample.tracked and side == "left",
        right_tracked=sample.tracked and side == "right",
        head_tracked=True,
        buttons=buttons,
        head=head,
        left=joints if side == "left" else empty,
        right=joints if side == "right" else empty,
    )
