"""MjModel -> USD with usd-core: one Xform prim per body, in the body hierarchy, and episodes as time samples.

Layout: /World (default prim, Z up, metres) holds an Xform per body under its parent body's Xform
(world children directly under /World). Each body Xform has a double-precision translate + orient op with its
pose relative to the parent body, a `mujoco:name` attribute with the body's exact name (prim names are sanitised),
and its geoms as children (Cube / Sphere / Capsule / Cylinder / Mesh, sizes in attributes, local pose in ops).
Physics: a UsdPhysics.Scene; bodies that move (a joint, or mocap) get RigidBodyAPI (mocap: kinematic) and
MassAPI; geoms that collide get CollisionAPI. `export_episode` writes the body transforms as time samples at
`fps` time codes per second, so any USD viewer plays the episode.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, UsdPhysics

from vrdagger.sim.geom_shapes import PLANE_THICKNESS, mesh_arrays, plane_half_extents

NAME_ATTR = "mujoco:name"


def prim_name(name: str, used: set[str]) -> str:
    """A valid, unique-among-siblings USD identifier for a MuJoCo name."""
    base = re.sub(r"[^A-Za-z0-9_]", "_", name) or "body"
    if base[0].isdigit():
        base = "_" + base
    out, k = base, 1
    while out in used:
        out, k = f"{base}_{k}", k + 1
    used.add(out)
    return out


def _set_pose(xf: UsdGeom.Xformable, pos, quat, time: Usd.TimeCode | None = None) -> None:
    ops = xf.GetOrderedXformOps()
    if not ops:
        ops = [xf.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble), xf.AddOrientOp(UsdGeom.XformOp.PrecisionDouble)]
    t = Usd.TimeCode.Default() if time is None else time
    ops[0].Set(Gf.Vec3d(*map(float, pos)), t)
    ops[1].Set(Gf.Quatd(float(quat[0]), Gf.Vec3d(*map(float, quat[1:]))), t)


def _local_poses(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """Each body's pose relative to its parent body, from the world poses in `data`."""
    pos = np.zeros((model.nbody, 3))
    quat = np.zeros((model.nbody, 4))
    quat[:, 0] = 1
    for b in range(1, model.nbody):
        parent = model.body_parentid[b]
        if parent == 0:
            pos[b], quat[b] = data.xpos[b], data.xquat[b]
            continue
        inv = np.zeros(4)
        mujoco.mju_negQuat(inv, data.xquat[parent])
        mujoco.mju_rotVecQuat(pos[b], data.xpos[b] - data.xpos[parent], inv)
        mujoco.mju_mulQuat(quat[b], inv, data.xquat[b])
    return pos, quat


def _add_geom(stage: Usd.Stage, model: mujoco.MjModel, g: int, path: Sdf.Path) -> None:
    kind = mujoco.mjtGeom(int(model.geom_type[g]))
    size = model.geom_size[g]
    t = mujoco.mjtGeom
    if kind == t.mjGEOM_BOX or kind == t.mjGEOM_PLANE:
        prim = UsdGeom.Cube.Define(stage, path)
        prim.CreateSizeAttr(2.0)
        half = size.copy() if kind == t.mjGEOM_BOX else np.array([*plane_half_extents(size), PLANE_THICKNESS / 2])
        scale = half
    elif kind == t.mjGEOM_SPHERE:
        prim = UsdGeom.Sphere.Define(stage, path)
        prim.CreateRadiusAttr(float(size[0]))
        scale = None
    elif kind == t.mjGEOM_CAPSULE or kind == t.mjGEOM_CYLINDER:
        prim = (UsdGeom.Capsule if kind == t.mjGEOM_CAPSULE else UsdGeom.Cylinder).Define(stage, path)
        prim.CreateRadiusAttr(float(size[0]))
        prim.CreateHeightAttr(float(2 * size[1]))
        prim.CreateAxisAttr("Z")
        scale = None
    elif kind == t.mjGEOM_ELLIPSOID:
        prim = UsdGeom.Sphere.Define(stage, path)
        prim.CreateRadiusAttr(1.0)
        scale = size.copy()
    elif kind == t.mjGEOM_MESH:
        vertices, faces = mesh_arrays(model, g)
        prim = UsdGeom.Mesh.Define(stage, path)
        prim.CreatePointsAttr([Gf.Vec3f(*map(float, v)) for v in vertices])
        prim.CreateFaceVertexCountsAttr([3] * len(faces))
        prim.CreateFaceVertexIndicesAttr([int(i) for i in faces.reshape(-1)])
        scale = None
    else:
        return
    xf = UsdGeom.Xformable(prim)
    _set_pose(xf, model.geom_pos[g], model.geom_quat[g])
    if scale is not None:
        xf.AddScaleOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*map(float, scale)))
    rgba = model.geom_rgba[g]
    prim.CreateDisplayColorAttr([Gf.Vec3f(*map(float, rgba[:3]))])
    if model.geom_contype[g] or model.geom_conaffinity[g]:
        UsdPhysics.CollisionAPI.Apply(prim.GetPrim())
    else:
        prim.CreatePurposeAttr(UsdGeom.Tokens.default_)


def build_stage(
    model: mujoco.MjModel, data: mujoco.MjData | None = None, stage: Usd.Stage | None = None
) -> tuple[Usd.Stage, list[Sdf.Path]]:
    """A stage of the model at `data`'s configuration (qpos0 if None); returns it and each body's prim path."""
    if data is None:
        data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    target = stage or Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(target, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(target, 1.0)
    world = UsdGeom.Xform.Define(target, "/World")
    target.SetDefaultPrim(world.GetPrim())
    UsdPhysics.Scene.Define(target, "/World/physicsScene").CreateGravityMagnitudeAttr(
        float(np.linalg.norm(model.opt.gravity))
    )
    pos, quat = _local_poses(model, data)
    paths: list[Sdf.Path] = [Sdf.Path("/World")]
    used: dict[Sdf.Path, set[str]] = {}
    moving = np.zeros(model.nbody, dtype=bool)
    for b in range(1, model.nbody):
        moving[b] = model.body_jntnum[b] > 0 or model.body_mocapid[b] >= 0
    for b in range(1, model.nbody):
        parent = paths[model.body_parentid[b]]
        name = model.body(b).name or f"body{b}"
        path = parent.AppendChild(prim_name(name, used.setdefault(parent, {"physicsScene"})))
        paths.append(path)
        xf = UsdGeom.Xform.Define(target, path)
        xf.GetPrim().CreateAttribute(NAME_ATTR, Sdf.ValueTypeNames.String).Set(name)
        _set_pose(xf, pos[b], quat[b])
        if moving[b]:
            rb = UsdPhysics.RigidBodyAPI.Apply(xf.GetPrim())
            if model.body_mocapid[b] >= 0:
                rb.CreateKinematicEnabledAttr(True)
            UsdPhysics.MassAPI.Apply(xf.GetPrim()).CreateMassAttr(float(model.body_mass[b]))
    world_geoms = used.setdefault(Sdf.Path("/World"), {"physicsScene"})
    for g in range(model.ngeom):
        b = model.geom_bodyid[g]
        parent = paths[b]
        siblings = world_geoms if b == 0 else used.setdefault(parent, set())
        gname = model.geom(g).name or f"geom{g}"
        _add_geom(target, model, g, parent.AppendChild(prim_name(gname, siblings)))
    return target, paths


def export_usd(model: mujoco.MjModel, path: str | Path, data: mujoco.MjData | None = None) -> Path:
    """Write the scene at `data`'s configuration to `path` (.usda text or .usd/.usdc binary)."""
    stage, _ = build_stage(model, data, Usd.Stage.CreateNew(str(path)))
    stage.GetRootLayer().Save()
    return Path(path)


def export_episode(model: mujoco.MjModel, states: Sequence[np.ndarray], path: str | Path, fps: float = 20.0) -> Path:
    """Write an episode: `states` is a sequence of qpos vectors, or (qpos, mocap_pos, mocap_quat) triples,
    one per frame at `fps`; body transforms become time samples 0 .. len-1."""
    data = mujoco.MjData(model)
    stage, paths = build_stage(model, data, Usd.Stage.CreateNew(str(path)))
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(max(len(states) - 1, 0))
    stage.SetTimeCodesPerSecond(fps)
    stage.SetFramesPerSecond(fps)
    xfs = [None] + [UsdGeom.Xformable(stage.GetPrimAtPath(p)) for p in paths[1:]]
    for frame, state in enumerate(states):
        if isinstance(state, tuple):
            data.qpos[:], data.mocap_pos[:], data.mocap_quat[:] = state
        else:
            data.qpos[:] = state
        mujoco.mj_kinematics(model, data)
        pos, quat = _local_poses(model, data)
        for b in range(1, model.nbody):
            if model.body_jntnum[b] > 0 or model.body_mocapid[b] >= 0 or _has_moving_ancestor(model, b):
                _set_pose(xfs[b], pos[b], quat[b], Usd.TimeCode(frame))
    stage.GetRootLayer().Save()
    return Path(path)


def _has_moving_ancestor(model: mujoco.MjModel, b: int) -> bool:
    b = model.body_parentid[b]
    while b > 0:
        if model.body_jntnum[b] > 0 or model.body_mocapid[b] >= 0:
            return True
        b = model.body_parentid[b]
    return False
