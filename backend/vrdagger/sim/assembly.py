"""Assemble a task scene and an embodiment into one MjModel, with MjSpec.

    task MJCF (assets/tasks/<task>.xml)      embodiment MJCF (assets/embodiments/<id>/<id>.xml)
                    \\                                     /
                     attach(root body, prefix "hand/") into a frame at the task's hand start pose
                                        |
          + free joint on the root body (the floating wrist), gravity compensation on the hand
          + mocap body "wrist_mocap" and a weld equality mocap -> root (relpose identity): 6-DoF wrist drive
          + contact sensors hand subtree <-> task objects (subtask detection)
          + userdata for the per-episode bookkeeping (`SceneIndex.USERDATA_*`) and the task's parameters

`SceneIndex` keeps every address the environment needs, so that stepping never looks names up.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import mujoco
import numpy as np

from vrdagger.sim.default_embodiment import DEFAULT_EMBODIMENT
from vrdagger.sim.embodiment import EmbodimentSpec, load_embodiment

HAND_PREFIX = "hand/"
WRIST_MOCAP = "wrist_mocap"
WRIST_WELD = "wrist_weld"
WRIST_FREE_JOINT = HAND_PREFIX + "wrist_free"

# userdata layout: episode bookkeeping first, the task's parameters from USERDATA_PARAMS on
USERDATA_SUCCESS = 0  # 1.0 once the task has succeeded (latched)
USERDATA_SUBTASK = 1  # 1.0 once the subtask has succeeded (latched)
USERDATA_SUCCESS_TIME = 2  # sim time of first success, -1 before
USERDATA_SUBTASK_TIME = 3  # sim time of first subtask success, -1 before
USERDATA_DIFFICULTY = 4  # 0 default, 1 hard
USERDATA_SEED = 5  # the reset seed (exact for seeds below 2**53)
USERDATA_STEP = 6  # control steps since reset
USERDATA_PARAMS = 8


@dataclass(frozen=True)
class SceneIndex:
    """Addresses into a compiled task+embodiment model."""

    task: str
    embodiment: str
    root_body: int
    free_qpos: int  # 7 entries: position, quaternion (w, x, y, z) of the wrist in the world
    free_dof: int  # 6 entries
    mocap: int  # the wrist mocap's index into mocap_pos / mocap_quat
    hand_qpos: np.ndarray  # (n,) qpos addresses of the actuated joints, in action order
    hand_dof: np.ndarray
    actuators: np.ndarray  # (n,) actuator ids, in action order
    ctrl_lo: np.ndarray
    ctrl_hi: np.ndarray
    touch_adr: np.ndarray  # (n_tips,) sensordata addresses of the fingertip touch sensors
    contact_adr: dict[str, int] = field(default_factory=dict)  # contact sensor name -> sensordata address
    hand_bodies: tuple[int, ...] = ()
    hand_geoms: tuple[int, ...] = ()
    wrist_camera: int = -1
    external_camera: int = -1
    nuserdata: int = USERDATA_PARAMS


def _add_contact_sensor(spec: mujoco.MjSpec, name: str, root: str, reftype: mujoco.mjtObj, refname: str) -> None:
    sensor = spec.add_sensor()
    sensor.name = name
    sensor.type = mujoco.mjtSensor.mjSENS_CONTACT
    sensor.objtype = mujoco.mjtObj.mjOBJ_XBODY  # the hand's whole subtree
    sensor.objname = root
    sensor.reftype = reftype
    sensor.refname = refname
    sensor.intprm[0] = 1  # data = found (number of matching contacts)
    sensor.intprm[1] = 1  # reduce = mindist
    sensor.intprm[2] = 1  # num = 1


def build_spec(task, embodiment: EmbodimentSpec) -> mujoco.MjSpec:
    """The combined MjSpec (not compiled). `task` is a `vrdagger.sim.tasks.base.Task`."""
    spec = mujoco.MjSpec.from_file(str(task.mjcf_path()))
    hand = embodiment.load_mjspec()
    root = hand.body(embodiment.root_body)
    if root is None:
        raise ValueError(f"embodiment {embodiment.name}: no body {embodiment.root_body!r} in {embodiment.mjcf}")
    pos, quat = task.hand_start_pose()
    frame = spec.worldbody.add_frame(pos=list(pos), quat=list(quat))
    attached = frame.attach_body(root, HAND_PREFIX, "")
    attached.add_freejoint(name=WRIST_FREE_JOINT)
    stack = [attached]
    while stack:  # the hand floats: compensate its weight so the weld only carries what it holds
        body = stack.pop()
        body.gravcomp = 1.0
        stack.extend(body.bodies)
    mocap = spec.worldbody.add_body(name=WRIST_MOCAP, mocap=True, pos=list(pos), quat=list(quat))
    mocap.add_site(name="wrist_target", size=[0.006, 0, 0], rgba=[0.2, 0.9, 0.2, 0.5], group=4)
    weld = spec.add_equality()
    weld.name = WRIST_WELD
    weld.type = mujoco.mjtEq.mjEQ_WELD
    weld.objtype = mujoco.mjtObj.mjOBJ_BODY
    weld.name1 = WRIST_MOCAP
    weld.name2 = HAND_PREFIX + embodiment.root_body
    weld.data = np.array([0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0], dtype=float)  # relpose = identity
    weld.solref = [0.005, 1.0]
    weld.solimp = [0.95, 0.99, 0.001, 0.5, 2]
    for name, reftype, refname in task.contact_sensors():
        _add_contact_sensor(spec, name, HAND_PREFIX + embodiment.root_body, reftype, refname)
    spec.nuserdata = USERDATA_PARAMS + task.n_params
    spec.visual.global_.offwidth = max(spec.visual.global_.offwidth, 640)
    spec.visual.global_.offheight = max(spec.visual.global_.offheight, 480)
    # cheap offscreen rendering (llvmpipe on CPUs): no multisampling, coarse tessellation of round geoms
    spec.visual.quality.offsamples = 0
    spec.visual.quality.numslices = 10
    spec.visual.quality.numstacks = 5
    spec.visual.quality.numquads = 1
    return spec


def index_scene(model: mujoco.MjModel, task_name: str, embodiment: EmbodimentSpec) -> SceneIndex:
    root = model.body(HAND_PREFIX + embodiment.root_body).id
    free = model.joint(WRIST_FREE_JOINT)
    joints = [model.joint(HAND_PREFIX + j.name) for j in embodiment.joints]
    actuators = np.array([model.actuator(HAND_PREFIX + j.actuator).id for j in embodiment.joints])
    touch = [model.sensor(HAND_PREFIX + s) for s in embodiment.touch_sensors]
    contact = {}
    for i in range(model.nsensor):
        if model.sensor_type[i] == mujoco.mjtSensor.mjSENS_CONTACT:
            contact[model.sensor(i).name] = int(model.sensor_adr[i])
    hand_bodies = tuple(b for b in range(model.nbody) if model.body_rootid[b] == root)
    hand_geoms = tuple(g for g in range(model.ngeom) if model.geom_bodyid[g] in hand_bodies)
    wrist_cam = -1
    if embodiment.wrist_camera:
        wrist_cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, HAND_PREFIX + embodiment.wrist_camera)
    return SceneIndex(
        task=task_name,
        embodiment=embodiment.name,
        root_body=root,
        free_qpos=int(free.qposadr[0]),
        free_dof=int(free.dofadr[0]),
        mocap=int(model.body(WRIST_MOCAP).mocapid[0]),
        hand_qpos=np.array([int(j.qposadr[0]) for j in joints]),
        hand_dof=np.array([int(j.dofadr[0]) for j in joints]),
        actuators=actuators,
        ctrl_lo=model.actuator_ctrlrange[actuators, 0].copy(),
        ctrl_hi=model.actuator_ctrlrange[actuators, 1].copy(),
        touch_adr=np.array([int(s.adr[0]) for s in touch], dtype=int),
        contact_adr=contact,
        hand_bodies=hand_bodies,
        hand_geoms=hand_geoms,
        wrist_camera=int(wrist_cam),
        external_camera=int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "external")),
        nuserdata=int(model.nuserdata),
    )


@lru_cache(maxsize=16)
def _compiled(task_name: str, embodiment_key: str) -> mujoco.MjModel:
    from vrdagger.sim.tasks import make_task

    task = make_task(task_name)
    return build_spec(task, load_embodiment(embodiment_key)).compile()


def compile_scene(task_name: str, embodiment: str = DEFAULT_EMBODIMENT) -> mujoco.MjModel:
    """The compiled model of a task with an embodiment (cached per process; never mutate it)."""
    return _compiled(task_name, embodiment)
