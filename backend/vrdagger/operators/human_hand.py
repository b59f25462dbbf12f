"""A parametric human right hand that emits the 25 WebXR hand joints, so a synthetic operator drives the same
path a headset does (keypoints -> retargeter -> env).

Hand frame H (as the robot hands'): origin at the wrist, x distal, y radial (thumb side), z dorsal. Finger f has
its knuckle (phalanx-proximal joint) at k_f, bone lengths (l1, l2, l3) and joint angles (abduction a, flexions
t1, t2, t3). With R_y(t) the rotation about +y that bends +x towards the palm (-z), the joints are

    MCP = k_f,  PIP = MCP + l1 R_z(a) R_y(t1) x,  DIP = PIP + l2 R_z(a) R_y(t1+t2) x,
    tip = DIP + l3 R_z(a) R_y(t1+t2+t3) x

The thumb's chain starts at the carpometacarpal joint c with direction u0 = (0.6, 0.8, 0), swung under the palm
by the opposition angle b about -x, and flexes about a_flex = R_x(-b) (-0.8, 0.6, 0).

Joint orientations follow WebXR: the local -Z axis points along the bone towards the fingertip, +Y out of the
back of the hand, X = Y x Z. Poses are (px, py, pz, qw, qx, qy, qz), in the world frame given the wrist pose, in
`vrdagger.protocol.frames.HAND_JOINTS` order. `from_xhand` maps an XHand command to human joint angles (MCP =
flex1, PIP = 0.9 flex2, DIP = 0.2 flex2; thumb opposition = bend, MCP = rota1, IP = rota2).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vrdagger.geometry.rotations import axis_angle_to_mat, mat_to_quat, quat_to_mat, r6_to_mat
from vrdagger.sim.embodiment import WEBXR_JOINTS

FINGERS = ("index", "middle", "ring", "pinky")
# The robot's distal link is rigid from its PIP: the human PIP takes 0.9 of its flexion and the DIP 0.2, so the
# chord PIP -> tip points along q1 + ~q2 (l3 / (l2 + l3) ~ 0.45) and the human fingertip stays on the robot's.
PIP_SHARE = 0.9
DIP_SHARE = 0.2


@dataclass(frozen=True)
class HumanHandModel:
    """Bone geometry of an adult right hand (m), uniformly scaled by `scale`."""

    scale: float = 1.0
    knuckles: dict[str, tuple[float, float, float]] = field(
        default_factory=lambda: {
            "index": (0.095, 0.027, 0.0),
            "middle": (0.098, 0.005, 0.0),
            "ring": (0.094, -0.017, 0.0),
            "pinky": (0.086, -0.037, 0.0),
        }
    )
    metacarpal_bases: dict[str, tuple[float, float, float]] = field(
        default_factory=lambda: {
            "index": (0.012, 0.018, 0.0),
            "middle": (0.012, 0.005, 0.0),
            "ring": (0.012, -0.008, 0.0),
            "pinky": (0.012, -0.02, 0.0),
        }
    )
    bones: dict[str, tuple[float, float, float]] = field(
        default_factory=lambda: {
            "index": (0.045, 0.026, 0.022),
            "middle": (0.048, 0.028, 0.023),
            "ring": (0.045, 0.027, 0.022),
            "pinky": (0.036, 0.02, 0.02),
        }
    )
    thumb_base: tuple[float, float, float] = (0.022, 0.030, -0.006)
    thumb_bones: tuple[float, float, float] = (0.040, 0.034, 0.032)


@dataclass
class HandAngles:
    """Human joint angles (rad). Fingers: abduction, MCP, PIP, DIP; thumb: opposition, CMC flex, MCP, IP."""

    fingers: dict[str, tuple[float, float, float, float]]
    thumb: tuple[float, float, float, float]


def from_xhand(q: np.ndarray) -> HandAngles:
    """Human angles for an XHand joint vector (action order, see `vrdagger.operators.experts.postures`)."""
    q = np.asarray(q, dtype=float)
    fingers = {"index": (q[3], q[4], PIP_SHARE * q[5], DIP_SHARE * q[5])}
    for name, i in (("middle", 6), ("ring", 8), ("pinky", 10)):
        fingers[name] = (0.0, q[i], PIP_SHARE * q[i + 1], DIP_SHARE * q[i + 1])
    return HandAngles(fingers, (q[0], 0.0, q[1], q[2]))


def from_gripper(q: np.ndarray) -> HandAngles:
    """A pinch whose thumb-index aperture follows the jaw opening (0 closed .. 0.045 open)."""
    closure = 1.0 - float(np.clip(np.asarray(q, dtype=float)[0] / 0.045, 0.0, 1.0))
    fingers = {"index": (0.0, 0.4 + 0.6 * closure, 0.5 * closure, 0.3 * closure)}
    for name in ("middle", "ring", "pinky"):
        fingers[name] = (0.0, 1.2, 1.2, 0.6)
    return HandAngles(fingers, (0.8 + 0.6 * closure, 0.0, 0.3 * closure, 0.3 * closure))


def _webxr_rot(bone_dir: np.ndarray, dorsal: np.ndarray) -> np.ndarray:
    """A WebXR joint frame: z = -bone direction, y = dorsal orthonormalised against z, x = y x z.

    Gram-Schmidt of (-bone, dorsal) gives the columns (z, y, z x y = -x), reordered here."""
    gs = r6_to_mat(np.concatenate([-np.asarray(bone_dir, dtype=np.float64), dorsal]))
    return np.stack([-gs[:, 2], gs[:, 1], gs[:, 0]], axis=-1)


def _ry(t: float) -> np.ndarray:
    return axis_angle_to_mat(np.array([0.0, 1.0, 0.0]), t)


def hand_joints_local(angles: HandAngles, model: HumanHandModel | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(25, 3) positions and (25, 3, 3) rotations in the hand frame H, WebXR joint order."""
    model = model or HumanHandModel()
    s = model.scale
    pos: dict[str, np.ndarray] = {"wrist": np.zeros(3)}
    rot: dict[str, np.ndarray] = {"wrist": _webxr_rot(np.array([1.0, 0, 0]), np.array([0, 0, 1.0]))}
    ex, ez = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    for f in FINGERS:
        abd, t1, t2, t3 = angles.fingers[f]
        base = s * np.array(model.metacarpal_bases[f])
        knuckle = s * np.array(model.knuckles[f])
        pos[f"{f}-finger-metacarpal"] = base
        rot[f"{f}-finger-metacarpal"] = _webxr_rot(knuckle - base, ez)
        rz = axis_angle_to_mat(ez, abd)
        p, cum = knuckle, 0.0
        names = ("phalanx-proximal", "phalanx-intermediate", "phalanx-distal", "tip")
        for k, (length, t) in enumerate(zip(s * np.array(model.bones[f]), (t1, t2, t3), strict=True)):
            cum += t
            r = rz @ _ry(cum)
            pos[f"{f}-finger-{names[k]}"] = p
            rot[f"{f}-finger-{names[k]}"] = _webxr_rot(r @ ex, r @ ez)
            p = p + length * (r @ ex)
        pos[f"{f}-finger-tip"] = p
        rot[f"{f}-finger-tip"] = rot[f"{f}-finger-phalanx-distal"]
    opp, cmc, mcp, ip = angles.thumb
    r_opp = axis_angle_to_mat(np.array([-1.0, 0, 0]), opp)
    u = r_opp @ np.array([0.6, 0.8, 0.0])
    flex_axis = r_opp @ np.array([-0.8, 0.6, 0.0])
    dorsal = r_opp @ ez
    p = s * np.array(model.thumb_base)
    names = ("thumb-metacarpal", "thumb-phalanx-proximal", "thumb-phalanx-distal")
    cum = 0.0
    for k, (length, t) in enumerate(zip(s * np.array(model.thumb_bones), (cmc, mcp, ip), strict=True)):
        cum += t
        r = axis_angle_to_mat(flex_axis, cum)
        d, n = r @ u, r @ dorsal
        pos[names[k]], rot[names[k]] = p, _webxr_rot(d, n)
        p = p + length * d
    pos["thumb-tip"], rot["thumb-tip"] = p, rot["thumb-phalanx-distal"]
    return np.array([pos[j] for j in WEBXR_JOINTS]), np.array([rot[j] for j in WEBXR_JOINTS])


def hand_joint_poses(
    angles: HandAngles, wrist_pos: np.ndarray, wrist_rot: np.ndarray, model: HumanHandModel | None = None
) -> np.ndarray:
    """(25, 7) world poses (px, py, pz, qw, qx, qy, qz) for a wrist at (wrist_pos, wrist_rot) (hand frame H)."""
    p, r = hand_joints_local(angles, model)
    wrist_rot = np.asarray(wrist_rot, dtype=float)
    if wrist_rot.shape == (4,):
        wrist_rot = quat_to_mat(wrist_rot)
    world_p = np.asarray(wrist_pos, dtype=float) + p @ wrist_rot.T
    world_r = wrist_rot @ r
    return np.concatenate([world_p, mat_to_quat(world_r)], axis=1)


def keypoints_for_command(
    embodiment: str, q: np.ndarray, wrist_pos: np.ndarray, wrist_rot: np.ndarray, model: HumanHandModel | None = None
) -> np.ndarray:
    """The 25 WebXR joint poses of a human hand making the commanded robot configuration at the commanded wrist."""
    angles = from_gripper(q) if embodiment == "parallel_gripper" else from_xhand(q)
    return hand_joint_poses(angles, wrist_pos, wrist_rot, model)
