"""Real episodes for the data tests: a small MuJoCo hand-like model stepped for real, its exact states recorded
with everything else a live session records. Shared by the tests and by the crash test's recording process."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from vrdagger.data.episode_meta import EpisodeMeta
from vrdagger.data.recorder import EpisodeRecorder
from vrdagger.data.step_record import StepRecord

MJCF = """
<mujoco model="finger_and_box">
  <option timestep="0.002"/>
  <worldbody>
    <light pos="0 0 2"/>
    <geom type="plane" size="1 1 0.1"/>
    <body name="palm" pos="0 0 0.2" mocap="true"><geom type="box" size="0.04 0.04 0.01"/></body>
    <body name="finger" pos="0 0 0.25">
      <joint name="j0" type="hinge" axis="0 1 0" range="-1.5 1.5" armature="0.002" damping="0.05"/>
      <geom type="capsule" fromto="0 0 0 0.06 0 0" size="0.01"/>
      <body pos="0.06 0 0">
        <joint name="j1" type="hinge" axis="0 1 0" range="0 1.8" armature="0.002" damping="0.05"/>
        <geom type="capsule" fromto="0 0 0 0.05 0 0" size="0.009"/>
      </body>
    </body>
    <body name="box" pos="0.1 0 0.05"><freejoint/><geom type="box" size="0.03 0.03 0.03"/></body>
  </worldbody>
  <actuator>
    <position name="a0" joint="j0" kp="5"/>
    <position name="a1" joint="j1" kp="5"/>
  </actuator>
</mujoco>
"""

STATE_SPEC = int(mujoco.mjtState.mjSTATE_INTEGRATION)
CONTROL_HZ = 30.0
SUBSTEPS = int(round(1 / CONTROL_HZ / 0.002))


class Sim:
    def __init__(self):
        self.model = mujoco.MjModel.from_xml_string(MJCF)
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)

    def state(self) -> np.ndarray:
        vector = np.empty(mujoco.mj_stateSize(self.model, STATE_SPEC))
        mujoco.mj_getState(self.model, self.data, vector, STATE_SPEC)
        return vector

    def step(self, targets: np.ndarray) -> None:
        self.data.ctrl[:] = targets
        for _ in range(SUBSTEPS):
            mujoco.mj_step(self.model, self.data)


def keypoints_at(t: float) -> np.ndarray:
    """A deterministic hand pose: 25 joints (position + unit quaternion) moving with t."""
    joints = np.arange(25, dtype=np.float32)[:, None]
    positions = 0.01 * joints * np.array([1.0, 0.5, 0.2], np.float32) + np.float32(0.05 * math.sin(t))
    angle = 0.5 * t
    quaternion = np.tile(np.array([0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)], np.float32), (25, 1))
    return np.concatenate([positions, quaternion], axis=1).astype(np.float32)


def image_at(step: int, camera: int, size: int = 96) -> np.ndarray:
    """A smooth test picture that changes with the step (smooth, so MP4 round trips stay close)."""
    y, x = np.mgrid[0:size, 0:size].astype(np.float32)
    red = 128 + 100 * np.sin((x + 3 * step) / 12.0 + camera)
    green = 128 + 100 * np.cos((y - 2 * step) / 15.0)
    blue = np.full_like(x, 60 + 40 * camera)
    return np.clip(np.stack([red, green, blue], axis=-1), 0, 255).astype(np.uint8)


def sim_meta(kind: str = "demo", cameras: bool = True, **overrides) -> EpisodeMeta:
    meta = EpisodeMeta(
        kind=kind,
        task_id=overrides.pop("task_id", None),
        control_hz=CONTROL_HZ,
        sim_state_spec=STATE_SPEC,
        sim_signature="finger_and_box",
        model_xml=MJCF,
        joint_names=["j0", "j1"],
        cameras={"wrist": (96, 96), "external": (96, 96)} if cameras else {},
        **overrides,
    )
    return meta


class FakeClock:
    """The recorder's clock, advanced by the test (steps must not depend on how fast the machine is)."""

    def __init__(self, start: float = 1000.0):
        self.now = start

    def __call__(self) -> float:
        return self.now


def record(
    store,
    database,
    n_steps: int,
    *,
    kind: str = "demo",
    cameras: bool = True,
    human_from: int | None = None,
    success: bool | None = True,
    finish: bool = True,
    chunk_steps: int = 32,
    on_step=None,
    chunk_process: bool = False,
    **meta,
):
    """Record one real episode: policy (or human) acting on the MuJoCo model, every field filled.

    Returns (recorder, expected) where expected holds the arrays as given to the recorder."""
    sim = Sim()
    clock = FakeClock()
    recorder = EpisodeRecorder(
        store,
        database,
        sim_meta(kind, cameras, **meta),
        clock=clock,
        chunk_steps=chunk_steps,
        chunk_process=chunk_process,
    )
    expected: dict[str, list] = {
        key: []
        for key in (
            "sim_state",
            "joint_targets",
            "ee_delta",
            "proprio",
            "keypoints",
            "sim_time",
            "t",
            "wrist",
            "external",
            "mode",
        )
    }
    recorder.add_segment("policy" if human_from != 0 else "human", "attempt")
    for step in range(n_steps):
        if human_from is not None and step == human_from and step > 0:
            recorder.add_segment("human", "correction", takeover_step=human_from)
        human = human_from is not None and step >= human_from
        t = step / CONTROL_HZ
        targets = np.array([0.8 * math.sin(t), 0.9 + 0.5 * math.cos(t)], np.float32)
        state = sim.state()
        record_step = StepRecord(
            sim_time=float(sim.data.time),
            proprio=np.concatenate([sim.data.qpos[:2], sim.data.qvel[:2]]),
            joint_targets=targets,
            ee_delta=np.full(9, step * 0.001, np.float32),
            sim_state=state,
            keypoints=keypoints_at(t) if human else None,
            mode="human" if human else "policy",
            alignment_error=0.01 if human else float("nan"),
            cameras={"wrist": image_at(step, 0), "external": image_at(step, 1)} if cameras else {},
        )
        for key, value in (
            ("sim_state", state),
            ("joint_targets", targets),
            ("ee_delta", record_step.ee_delta),
            ("proprio", record_step.proprio.astype(np.float32)),
            ("sim_time", sim.data.time),
            ("t", t),
            ("mode", 1 if human else 0),
            ("keypoints", record_step.keypoints if human else np.full((25, 7), np.nan, np.float32)),
        ):
            expected[key].append(np.array(value))
        if cameras:
            expected["wrist"].append(record_step.cameras["wrist"])
            expected["external"].append(record_step.cameras["external"])
        clock.now = 1000.0 + t
        recorder.append(record_step)
        sim.step(targets)
        if on_step is not None:
            on_step(step)
    arrays = {key: np.stack(value) for key, value in expected.items() if value}
    if finish:
        recorder.finish(success=success, subtask_success={"grasp": True}, completion_time_s=n_steps / CONTROL_HZ)
    return recorder, arrays
