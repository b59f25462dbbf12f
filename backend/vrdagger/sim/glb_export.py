"""MjModel -> GLB: one glTF node per MuJoCo body, named as the body, holding that body's visual geoms.

Body nodes sit flat under the scene root and carry the body's world pose at the model's reference
configuration (`qpos0`); the client moves them with the world poses of the POSES stream, so the hierarchy
does not have to be re-derived in the browser. Geoms are children of their body node with their local pose.
Coordinates stay MuJoCo's (Z up, metres).
"""

from __future__ import annotations

import mujoco
import numpy as np
import trimesh
import trimesh.visual  # a subpackage: named here so that its attribute is declared, not only set at runtime

from vrdagger.sim.geom_shapes import PLANE_THICKNESS, mesh_arrays, plane_half_extents


def _pose_matrix(pos: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
    matrix = np.eye(4)
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, np.asarray(quat_wxyz, dtype=np.float64))
    matrix[:3, :3] = rotation.reshape(3, 3)
    matrix[:3, 3] = pos
    return matrix


def geom_mesh(model: mujoco.MjModel, geom_id: int) -> trimesh.Trimesh | None:
    """Tessellate one geom in its own frame; None for geom types that have nothing to draw."""
    kind = model.geom_type[geom_id]
    size = model.geom_size[geom_id]
    types = mujoco.mjtGeom
    if kind == types.mjGEOM_PLANE:
        half_x, half_y = plane_half_extents(size)
        mesh = trimesh.creation.box(extents=(2 * half_x, 2 * half_y, PLANE_THICKNESS))
        mesh.apply_translation((0, 0, -PLANE_THICKNESS / 2))
    elif kind == types.mjGEOM_BOX:
        mesh = trimesh.creation.box(extents=2 * size)
    elif kind == types.mjGEOM_SPHERE:
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    elif kind == types.mjGEOM_CAPSULE:
        mesh = trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=(12, 12))
    elif kind == types.mjGEOM_CYLINDER:
        mesh = trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=24)
    elif kind == types.mjGEOM_ELLIPSOID:
        mesh = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
        mesh.apply_scale(size)
    elif kind == types.mjGEOM_MESH:
        vertices, faces = mesh_arrays(model, geom_id)
        mesh = trimesh.Trimesh(vertices=vertices.copy(), faces=faces.copy(), process=False)
    else:  # heightfields, SDFs and the like: not drawn
        return None
    return mesh


def _is_visible(model: mujoco.MjModel, geom_id: int) -> bool:
    # Groups 0-2 are visible by MuJoCo's default convention; fully transparent geoms are collision-only.
    return model.geom_group[geom_id] <= 2 and model.geom_rgba[geom_id][3] > 0


def _geom_rgba(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    material = model.geom_matid[geom_id]
    rgba = model.mat_rgba[material] if material >= 0 else model.geom_rgba[geom_id]
    return np.clip(np.asarray(rgba) * 255, 0, 255).astype(np.uint8)


def body_names(model: mujoco.MjModel) -> list[str]:
    """Body names in id order; unnamed bodies get `body<id>` so that every node has a name."""
    return [model.body(i).name or f"body{i}" for i in range(model.nbody)]


def model_to_scene(model: mujoco.MjModel) -> trimesh.Scene:
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    scene = trimesh.Scene(base_frame="mujoco_scene_root")  # "world" is a MuJoCo body name
    names = body_names(model)
    for body_id, name in enumerate(names):
        scene.graph.update(
            frame_from=scene.graph.base_frame,
            frame_to=name,
            matrix=_pose_matrix(data.xpos[body_id], data.xquat[body_id]),
        )
    for geom_id in range(model.ngeom):
        if not _is_visible(model, geom_id):
            continue
        mesh = geom_mesh(model, geom_id)
        if mesh is None:
            continue
        material = trimesh.visual.material.PBRMaterial(
            baseColorFactor=_geom_rgba(model, geom_id), metallicFactor=0.0, roughnessFactor=0.8
        )
        mesh.visual = trimesh.visual.TextureVisuals(material=material)
        body = names[model.geom_bodyid[geom_id]]
        geom_name = model.geom(geom_id).name or f"geom{geom_id}"
        scene.add_geometry(
            mesh,
            geom_name=f"{body}/{geom_name}",
            node_name=f"{body}/{geom_name}",
            parent_node_name=body,
            transform=_pose_matrix(model.geom_pos[geom_id], model.geom_quat[geom_id]),
        )
    return scene


def model_to_glb(model: mujoco.MjModel) -> bytes:
    glb = model_to_scene(model).export(file_type="glb")
    if not isinstance(glb, bytes):  # trimesh's export returns text or dicts for other file types
        raise TypeError(f"trimesh exported a {type(glb).__name__} for GLB, not bytes")
    return glb
