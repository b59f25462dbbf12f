"""Export an embodiment's MJCF hand to URDF (kinematics only), for tools that need URDF (dex-retargeting).

One URDF link per MuJoCo body of the hand subtree, one joint per hinge (revolute) / slide (prismatic) joint
with the body offset as its origin (xyz + rpy) and MuJoCo's axis and range; a joint that follows another
through a linear joint equality becomes a `<mimic>` joint. Every site becomes a massless link on a fixed joint,
so keypoints can be named as links. Joint anchors must sit at the body origin (true for our hands).
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

from vrdagger.sim.embodiment import EmbodimentSpec


def _rpy(quat: np.ndarray) -> tuple[float, float, float]:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, quat)
    r = m.reshape(3, 3)
    pitch = float(np.arcsin(-np.clip(r[2, 0], -1, 1)))
    if abs(np.cos(pitch)) > 1e-9:
        roll, yaw = float(np.arctan2(r[2, 1], r[2, 2])), float(np.arctan2(r[1, 0], r[0, 0]))
    else:
        roll, yaw = float(np.arctan2(-r[1, 2], r[1, 1])), 0.0
    return roll, pitch, yaw


def _origin(pos, quat) -> str:
    r, p, y = _rpy(np.asarray(quat, float))
    return f'<origin xyz="{pos[0]:.9g} {pos[1]:.9g} {pos[2]:.9g}" rpy="{r:.9g} {p:.9g} {y:.9g}"/>'


def to_urdf(spec: EmbodimentSpec) -> str:
    model = spec.load_mjspec().compile()
    root = model.body(spec.root_body).id
    inside = {root}
    for b in range(root + 1, model.nbody):
        if int(model.body_parentid[b]) in inside:
            inside.add(b)
    mimic = {}
    for e in range(model.neq):
        if int(model.eq_type[e]) == int(mujoco.mjtEq.mjEQ_JOINT) and model.eq_obj2id[e] >= 0:
            c = model.eq_data[e]
            mimic[int(model.eq_obj1id[e])] = (model.joint(int(model.eq_obj2id[e])).name, float(c[1]), float(c[0]))
    lines = [f"<robot name={quoteattr(spec.name)}>"]
    inertial = (
        '<inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>'
    )
    for b in sorted(inside):
        lines.append(f"  <link name={quoteattr(model.body(b).name)}>{inertial}</link>")
    for b in sorted(inside - {root}):
        parent = model.body(int(model.body_parentid[b])).name
        name = model.body(b).name
        origin = _origin(model.body_pos[b], model.body_quat[b])
        if model.body_jntnum[b] == 0:
            lines.append(
                f'  <joint name={quoteattr(name + "_fixed")} type="fixed"><parent link={quoteattr(parent)}/>'
                f"<child link={quoteattr(name)}/>{origin}</joint>"
            )
            continue
        if model.body_jntnum[b] > 1:
            raise ValueError(f"body {name!r} has several joints; URDF export supports one")
        j = int(model.body_jntadr[b])
        if np.linalg.norm(model.jnt_pos[j]) > 1e-9:
            raise ValueError(f"joint {model.joint(j).name!r} is not at its body origin")
        kind = "revolute" if int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE) else "prismatic"
        ax = model.jnt_axis[j]
        lo, hi = model.jnt_range[j]
        extra = ""
        if j in mimic:
            src, mult, off = mimic[j]
            extra = f'<mimic joint={quoteattr(src)} multiplier="{mult:.9g}" offset="{off:.9g}"/>'
        lines.append(
            f'  <joint name={quoteattr(model.joint(j).name)} type="{kind}"><parent link={quoteattr(parent)}/>'
            f'<child link={quoteattr(name)}/>{origin}<axis xyz="{ax[0]:.9g} {ax[1]:.9g} {ax[2]:.9g}"/>'
            f'<limit lower="{lo:.9g}" upper="{hi:.9g}" effort="10" velocity="10"/>{extra}</joint>'
        )
    for s in range(model.nsite):
        b = int(model.site_bodyid[s])
        if b not in inside:
            continue
        name = model.site(s).name
        lines.append(f"  <link name={quoteattr(name)}/>")
        lines.append(
            f'  <joint name={quoteattr(name + "_site")} type="fixed">'
            f"<parent link={quoteattr(model.body(b).name)}/>"
            f"<child link={quoteattr(name)}/>{_origin(model.site_pos[s], model.site_quat[s])}</joint>"
        )
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def export_urdf(spec: EmbodimentSpec, path: str | Path) -> Path:
    path = Path(path)
    path.write_text(to_urdf(spec))
    return path
