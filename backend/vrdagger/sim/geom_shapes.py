"""What both scene exporters (glTF for the page, USD) read off a compiled model's geoms: mesh arrays and the
drawn size of planes (MuJoCo's size 0 means an infinite plane)."""

from __future__ import annotations

import mujoco
import numpy as np

PLANE_THICKNESS = 0.002
PLANE_DEFAULT_HALF = 5.0  # an infinite plane (size 0) is drawn this large


def plane_half_extents(size: np.ndarray) -> tuple[float, float]:
    return float(size[0] or PLANE_DEFAULT_HALF), float(size[1] or PLANE_DEFAULT_HALF)


def mesh_arrays(model: mujoco.MjModel, geom_id: int) -> tuple[np.ndarray, np.ndarray]:
    """A mesh geom's vertices (V, 3) and triangles (F, 3), in the geom's frame (views into the model)."""
    mesh_id = model.geom_dataid[geom_id]
    start, count = model.mesh_vertadr[mesh_id], model.mesh_vertnum[mesh_id]
    face_start, face_count = model.mesh_faceadr[mesh_id], model.mesh_facenum[mesh_id]
    return model.mesh_vert[start : start + count], model.mesh_face[face_start : face_start + face_count]
